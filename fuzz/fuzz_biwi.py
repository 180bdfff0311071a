"""atheris target: BIWI depth .bin, .cal, pose .txt, one frame / a sequence (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["biwi_depth", "biwi_cal", "biwi_pose", "biwi_frame"])
