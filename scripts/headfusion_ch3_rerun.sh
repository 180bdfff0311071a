#!/usr/bin/env bash
# docs/RESULTS.md chapter 3 rerun: every HeadFusion variant and ablation over 3 seeds on the out-of-model
# synthetic benchmark with dlib initialisation, the stiffness sweep, the UbiPose-like sequence, IGT against
# the annotation noise and the real BIWI frame. Run from the repository root:
#   nohup bash scripts/headfusion_ch3_rerun.sh > outputs/headfusion_ch3.log 2>&1 &
# then python -m nodgaze.headpose.report outputs/headfusion_ch3/<block> --seeds [--with <block>] --reference ...
# (mean ± std over seeds, block bootstrap CI and sign-flip p over sequences; nodgaze.headpose.significance).
# Sizes keep it near 1.5 h on the shared 2-core machine under load (~4x slower than idle): FRAMES=90 per
# main sequence (4 sequences); at < 100 frames the pose-bias correction (every 100 tracked frames, §3.5.4)
# never runs, so no_correction is only in the UbiPose-like block (240 frames). The stiffness sweep and the
# UbiPose-like KLT comparison run on both the 3dmm system (the fit without reconstruction) and HeadFusion.
set -u
PY=${PY:-.venv/bin/python}
OUT=${OUT:-outputs/headfusion_ch3}
F=${FRAMES:-90}
FU=${FRAMES_UBIPOSE:-240}
run() { echo "== $(date -u +%H:%M:%S) $*"; nice -n 5 "$PY" evaluate.py "$@" || echo "!! failed: $*"; }
common=(experiment=headfusion_synthetic data.frames="$F" task.video=false)
ubi=(experiment=headfusion_ubipose 'data.scripts=[ubipose]' data.frames="$FU" task.video=false)
run -m "${common[@]}" seed=0,1,2 headpose.variant=mean_shape,3dmm,fhm,headfusion,no_klt,no_sym,no_fitting,no_klt_lap_sym \
    hydra.sweep.dir="$OUT/variants"
run -m "${common[@]}" seed=0,1,2 headpose.variant=3dmm headpose.c=0.01,100 hydra.sweep.dir="$OUT/stiffness"
run -m "${common[@]}" seed=0,1,2 headpose.variant=headfusion headpose.c=0.01,100 hydra.sweep.dir="$OUT/stiffness_full"
run -m "${ubi[@]}" seed=0,1,2 headpose.variant=3dmm headpose.use_klt=true,false hydra.sweep.dir="$OUT/ubipose"
run -m "${ubi[@]}" seed=0,1,2 headpose.variant=headfusion,no_klt,no_correction hydra.sweep.dir="$OUT/ubipose_full"
run -m experiment=headfusion_igt seed=0 data.frames="$F" task.annotation_noise_px=0.5,1.5,3.0 hydra.sweep.dir="$OUT/igt_noise"
run experiment=headfusion_biwi data.root=../shared/fixtures/biwi/hpdb hydra.run.dir="$OUT/biwi_frame"
echo "== $(date -u +%H:%M:%S) done"
