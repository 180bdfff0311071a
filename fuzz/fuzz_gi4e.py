"""atheris target: GI4E label files, labels + images (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["gi4e_labels", "gi4e"])
