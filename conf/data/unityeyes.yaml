# python evaluate.py task=inspect_data data=unityeyes data.root=/path/to/UnityEyes
# python train.py data=unityeyes data.root=/path/to/UnityEyes   (synthetic pretraining, thesis §5.7.3)
# UnityEyes renders (imgs/N.jpg + N.json): random crop centres/sizes for training, fixed crops for
# validation/test (thesis §5.6.4); subjects = skin textures (20 people); data/README.md
defaults:
  - common/gaze@_here_
  - common/reader@source
  - common/reader@test_source
  - _self_
root: ${paths.data_dir}/UnityEyes
source:
  name: unityeyes
  reader:
    jitter: [0.1, 0.1]   # random centre shift (eye widths) and size factor 1 +- 0.1
    crops_per_image: 1
    seed: 0
    color: false
    fallback_eye_width: 0.45
    max_images: null
test_source:
  name: unityeyes
  reader: ${data.source.reader}
  overrides:
    jitter: null
    crops_per_image: 1
val_from: test_source   # validate on fixed crops, like the test split
protocol: random
val_subjects: 2
test_subjects: 4
