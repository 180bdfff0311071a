"""atheris target: Eyediap calibration, frame tables, a whole session (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["eyediap_calibration", "eyediap_table", "eyediap"])
