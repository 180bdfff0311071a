# Test a trained checkpoint: python evaluate.py ckpt_path=outputs/train/runs/<stamp>/checkpoints/best.ckpt
defaults:
  - task_schema
  - _self_
name: test_checkpoint
fn: nodgaze.core.training.test_checkpoint
