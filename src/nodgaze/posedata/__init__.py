"""Head-pose data files, beside the eye model on the floor every producer and consumer reaches
(docs/ARCHITECTURE.md): :mod:`.pose_csv` (the pose-sequence and gesture CSVs of docs/conventions.md) that
the tracker and the generators write and the nod detector reads. Depends on :mod:`nodgaze.core` (errors)
and :mod:`nodgaze.geometry` only."""
