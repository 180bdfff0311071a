#!/usr/bin/env bash
# docs/RESULTS.md chapter 3 rerun: every HeadFusion variant and ablation over 3 seeds on the out-of-model
# synthetic benchmark with dlib initialisation, the UbiPose-like sequence, the stiffness sweep and IGT.
# Run from the repository root:  nohup bash scripts/headfusion_ch3_rerun.sh > outputs/headfusion_ch3.log 2>&1 &
# then: python -m nodgaze.headpose.report outputs/headfusion_ch3/<block> --seeds   (tables with mean ± std
# over seeds and the per-sequence block bootstrap, nodgaze.headpose.significance)
# FRAMES (default 90) keeps the whole set near an hour on a loaded 2-core machine; at < 100 frames the
# pose-bias correction (every 100 tracked frames, §3.5.4) never runs, so no_correction is only in the
# UbiPose block (240 frames).
set -u
PY=${PY:-.venv/bin/python}
OUT=${OUT:-outputs/headfusion_ch3}
F=${FRAMES:-90}
FU=${FRAMES_UBIPOSE:-240}
run() { echo "== $(date -u +%H:%M:%S) $*"; nice -n 5 "$PY" evaluate.py "$@" || echo "!! failed: $*"; }
common=(experiment=headfusion_synthetic data.frames="$F" task.video=false)
run -m "${common[@]}" seed=0,1,2 headpose.variant=mean_shape,3dmm,fhm,headfusion,no_klt,no_sym,no_fitting,no_klt_lap_sym \
    hydra.sweep.dir="$OUT/variants"
run -m experiment=headfusion_ubipose 'data.scripts=[ubipose]' data.frames="$FU" task.video=false seed=0,1,2 \
    headpose.variant=headfusion,no_klt,no_correction hydra.sweep.dir="$OUT/ubipose"
run -m "${common[@]}" seed=0,1,2 headpose.c=0.01,100 hydra.sweep.dir="$OUT/stiffness"
run experiment=headfusion_igt seed=0 data.frames="$F" hydra.run.dir="$OUT/igt"
echo "== $(date -u +%H:%M:%S) done"
