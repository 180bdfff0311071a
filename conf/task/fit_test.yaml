# Fit a LightningModule on a DataModule, then test the best checkpoint.
defaults:
  - task_schema
  - _self_
name: fit_test
fn: nodgaze.core.training.fit_and_test
