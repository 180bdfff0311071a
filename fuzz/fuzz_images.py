"""atheris target: images (data.common.read_image / decode_image) (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["image"])
