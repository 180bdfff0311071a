"""atheris target: pose and gesture CSV files (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["pose_csv", "gestures_csv"])
