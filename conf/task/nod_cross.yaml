# Nod detection, cross-dataset (thesis §4.6.2): train on nod.train_root, test on nod.test_root.
name: nod_cross
fn: nodgaze.nod.tasks.evaluate_cross_dataset
