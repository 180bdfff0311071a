# The embedded synthetic conversations (nod.generator) instead of a folder.
defaults:
  - default
  - _self_
source: synthetic
