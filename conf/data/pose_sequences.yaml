# A folder of <name>.pose.csv + <name>.gestures.csv pairs (format: docs/conventions.md), optional manifest.csv (file,person).
# Schema and default (root: null): nodgaze.nod.config.PoseSequencesData; set data.root=<folder>.
defaults:
  - pose_sequences_schema
  - _self_
