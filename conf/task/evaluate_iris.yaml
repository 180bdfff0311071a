# Iris-centre localisation of a trained CLGM / MTL checkpoint (thesis §5.7.4, Tab. 5.1)
name: evaluate_iris
fn: nodgaze.gaze.tasks.evaluate_iris
