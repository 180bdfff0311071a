# Pretraining on the auxiliary synthetic samples alone (thesis §5.7.3: all models are pretrained on synthetic
# data); correct=true adds the CLGM correction (§5.6.3) on the real training subjects (CrtCLGM + MTL).
_target_: nodgaze.gaze.pretrain.pretrain_on_synthetic
_partial_: true
epochs: 2
correct: false
batch_size: ${data.batch_size}
