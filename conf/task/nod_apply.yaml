# Apply a trained nod/shake detector to one pose CSV (nod.input): writes <name>.gestures.csv + a plot.
name: nod_apply
fn: nodgaze.nod.tasks.apply
