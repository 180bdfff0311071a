"""atheris target: RGB-D folders: intrinsics.yaml, segments.csv, frames, pose CSV, landmarks (see fuzz/common.py; run with `make fuzz`)."""

from common import main

if __name__ == "__main__":
    main(["rgbd_intrinsics", "rgbd_segments", "rgbd_folder"])
