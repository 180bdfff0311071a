#!/usr/bin/env bash
# docs/RESULTS.md chapter 3 rerun: every HeadFusion variant and ablation over 3 seeds on the out-of-model
# synthetic benchmark with dlib initialisation, the UbiPose-like sequence, the stiffness sweep and IGT.
# Run from the repository root:  nohup bash scripts/headfusion_ch3_rerun.sh > outputs/headfusion_ch3.log 2>&1 &
# then: python -m nodgaze.headpose.report outputs/headfusion_ch3/<block> --seeds [--with <block>]
# (mean ± std over seeds and a block bootstrap over sequences, nodgaze.headpose.significance).
# Sizes fit ~1.5 h on the shared 2-core machine under load (~4x slower than idle): FRAMES=90 per main
# sequence (4 sequences); at < 100 frames the pose-bias correction (every 100 tracked frames, §3.5.4)
# never runs, so no_correction can only differ on longer sequences (BLOCKS=full adds it on ubipose).
# BLOCKS=lite (what docs/RESULTS.md reports) runs the UbiPose-like KLT comparison and the stiffness sweep
# on the 3dmm system (fitting, no reconstruction: ~3x cheaper); BLOCKS=full on HeadFusion itself.
set -u
PY=${PY:-.venv/bin/python}
OUT=${OUT:-outputs/headfusion_ch3}
F=${FRAMES:-90}
FU=${FRAMES_UBIPOSE:-240}
BLOCKS=${BLOCKS:-lite}
run() { echo "== $(date -u +%H:%M:%S) $*"; nice -n 5 "$PY" evaluate.py "$@" || echo "!! failed: $*"; }
common=(experiment=headfusion_synthetic data.frames="$F" task.video=false)
ubi=(experiment=headfusion_ubipose 'data.scripts=[ubipose]' data.frames="$FU" task.video=false)
run -m "${common[@]}" seed=0,1,2 headpose.variant=mean_shape,3dmm,fhm,headfusion,no_sym,no_fitting,no_klt_lap_sym \
    hydra.sweep.dir="$OUT/variants"
if [ "$BLOCKS" = full ]; then
  run -m "${ubi[@]}" seed=0,1,2 headpose.variant=headfusion,no_klt,no_correction hydra.sweep.dir="$OUT/ubipose_full"
  run -m "${common[@]}" seed=0,1,2 headpose.variant=headfusion headpose.c=0.01,100 hydra.sweep.dir="$OUT/stiffness_full"
else
  run -m "${ubi[@]}" seed=0,1,2 headpose.variant=3dmm headpose.use_klt=true,false hydra.sweep.dir="$OUT/ubipose"
  run -m "${common[@]}" seed=0,1,2 headpose.variant=3dmm headpose.c=0.01,100 hydra.sweep.dir="$OUT/stiffness"
fi
run experiment=headfusion_igt seed=0 data.frames="$F" hydra.run.dir="$OUT/igt"
echo "== $(date -u +%H:%M:%S) done"
