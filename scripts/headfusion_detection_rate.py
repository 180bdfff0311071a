"""dlib detection rate on the synthetic frames: per sequence, over frontal frames (|yaw|, |pitch| < 30°,
no hand) and over all frames with >= 45 visible landmarks. Usage: python scripts/headfusion_detection_rate.py data/cache/rgbd_synthetic/<key> ... (docs/RESULTS.md chapter 3)"""
import sys
from pathlib import Path

import numpy as np

from nodgaze.geometry import rotation_matrix_to_euler
from nodgaze.headpose.init import DlibLandmarkDetector
from nodgaze.headpose.io.rgbd_folder import read_rgbd_folder

det = DlibLandmarkDetector()
tot = {"frontal": [0, 0], "visible": [0, 0]}
for root in sys.argv[1:]:
    for d in sorted(p for p in Path(root).iterdir() if (p / "intrinsics.yaml").is_file()):
        seq = read_rgbd_folder(d)
        occ = seq.in_segment("occlusion")
        res = {"frontal": [0, 0], "visible": [0, 0]}
        for i in range(0, len(seq), 2):
            f = seq.frames[i]
            ypr = np.degrees(rotation_matrix_to_euler(seq.gt_R[i]))
            nvis = int(np.isfinite(f.landmarks_2d).all(1).sum())
            frontal = abs(ypr[0]) < 30 and abs(ypr[1]) < 30 and not occ[i]
            if not (frontal or nvis >= 45):
                continue
            lm = det.detect(f)
            ok = lm is not None and np.nanmedian(np.linalg.norm(lm - f.landmarks_2d, axis=1)) < 10
            for k, c in (("frontal", frontal), ("visible", nvis >= 45)):
                if c:
                    res[k][0] += ok
                    res[k][1] += 1
                    tot[k][0] += ok
                    tot[k][1] += 1
        print(root.split('/')[-1], d.name, {k: f"{a}/{b}" for k, (a, b) in res.items()}, flush=True)
print("total", {k: f"{a}/{b} = {a / max(b, 1):.1%}" for k, (a, b) in tot.items()})
