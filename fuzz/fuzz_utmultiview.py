"""atheris target: UTMultiview label csv + image zip (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["utmultiview"])
