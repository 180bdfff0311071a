"""atheris target: ColumbiaGaze file names and images (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["columbiagaze_name", "columbiagaze"])
