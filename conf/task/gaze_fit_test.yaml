# Gaze models (thesis ch. 5): optional synthetic pretraining (+ CLGM correction), fit on the mixed batches, test.
name: fit_test
fn: nodgaze.gaze.tasks.fit_test_gaze
