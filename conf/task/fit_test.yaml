# Fit a LightningModule on a DataModule, then test the best checkpoint.
name: fit_test
fn: nodgaze.core.training.fit_and_test
