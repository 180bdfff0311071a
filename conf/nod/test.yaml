# nod_test: a saved model is tested, nothing is trained; with nod.source=synthetic the generator setting keeps
# its own tracker noise (null), e.g. nod.generator.setting=test_mix uses its `assumed` preset.
defaults:
  - default
  - _self_
generator:
  noise: null
