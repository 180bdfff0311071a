# The embedded table session with four times the look-downs (12 a minute instead of 3; seed 1): the test set
# of gaze as a nod feature (docs/nod.md, "Gaze as a nod feature"). Same layout as examples/session; its
# recordings are generated on first use. python analyze.py input=examples/session_lookdowns hydra.run.dir=D
# python analyze.py input=examples/session hydra.run.dir=D — the embedded 4-person session (docs/analysis.md, "Sessions").
# Its recordings are generated on first use (nodgaze.synth.session, cached under data/cache/session_synthetic/):
# 'synthetic:<name>' = that person's RGB-D recording / speech activity; truth: synthetic = who looks at whom.
# Room frame: origin at the table-top centre, y up, mm. camera_to_room maps camera to room: X_room = R X_cam + t.
schema: nodgaze.session/1
name: embedded_table_lookdowns
synthetic: {seed: 1, lookdown_rate: 12.0}   # nodgaze.synth.session.SessionConfig fields (the layout below must match them)
truth: synthetic
participants:
  - name: p1
    recording: synthetic:p1
    speech: synthetic:p1
    time_offset_s: 0.0
    camera_to_room:
      - [-1.000000, 0.000000, 0.000000, 0.000000]
      - [0.000000, -0.989586, 0.143940, 370.000]
      - [0.000000, 0.143940, 0.989586, 250.000]
      - [0.000000, 0.000000, 0.000000, 1.000000]
  - name: p2
    recording: synthetic:p2
    speech: synthetic:p2
    time_offset_s: 0.0
    camera_to_room:
      - [0.000000, 0.143940, 0.989586, 250.000]
      - [0.000000, -0.989586, 0.143940, 370.000]
      - [1.000000, 0.000000, 0.000000, 0.000000]
      - [0.000000, 0.000000, 0.000000, 1.000000]
  - name: p3
    recording: synthetic:p3
    speech: synthetic:p3
    time_offset_s: 0.0
    camera_to_room:
      - [1.000000, 0.000000, 0.000000, 0.000000]
      - [0.000000, -0.989586, 0.143940, 370.000]
      - [0.000000, -0.143940, -0.989586, -250.000]
      - [0.000000, 0.000000, 0.000000, 1.000000]
  - name: p4
    recording: synthetic:p4
    speech: synthetic:p4
    time_offset_s: 0.0
    camera_to_room:
      - [0.000000, -0.143940, -0.989586, -250.000]
      - [0.000000, -0.989586, 0.143940, 370.000]
      - [-1.000000, 0.000000, 0.000000, 0.000000]
      - [0.000000, 0.000000, 0.000000, 1.000000]
targets:
  - {name: cup, position_mm: [0.0, 40.0, 0.0]}
