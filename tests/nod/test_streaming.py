"""The nod detector's labels decided while the poses arrive (nod.streaming; the analysis's inline video,
docs/analysis.md "The video during the frame loop"): the same labels as one call on the whole recording, each
frame decided a bounded number of frames later except where an open hysteresis run makes it wait."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nodgaze.nod.decoding import Decoder
from nodgaze.nod.detector import detect_in_blocks
from nodgaze.nod.model_io import load_model, shipped_model_path
from nodgaze.nod.streaming import StreamingLabels
from nodgaze.posedata.pose_csv import pose_rows_as_read
from nodgaze.synth.motion.conversation import MotionConfig, TrackerNoise, generate_conversation


def test_an_open_run_below_threshold_on_waits_for_its_end():
    """The hysteresis (threshold_on 0.5, threshold_off -1.5): a run above -1.5 is an event only if it reaches
    0.5 somewhere, so its frames are undecided until it does or ends; the frames before it are final."""
    dec = Decoder(smooth=1, threshold_on=0.5, threshold_off=-1.5, min_len=3)
    s = np.array([-3.0] * 5 + [-1.0] * 6)  # a run from frame 5 on, not yet at 0.5
    lab, final, cut = dec.decode_prefix(s[:, None])
    assert final == 5 and (lab == 0).all() and cut == 4
    lab, final, _ = dec.decode_prefix(np.concatenate([s, [1.0]])[:, None])  # it reaches 0.5: an event
    assert final == 12 and (lab[5:] == 1).all()
    lab, final, _ = dec.decode_prefix(np.concatenate([s, [-3.0]])[:, None])  # it ends below: no event
    assert final == 12 and (lab == 0).all()
    # a label run shorter than min_len at the end may still grow (or be dropped): it waits
    lab, final, _ = dec.decode_prefix(np.array([-3.0, -3.0, 1.0, 1.0])[:, None])
    assert final == 2
    # causal: final as soon as the margins are
    assert Decoder(1, 0.5, 0.0, 3, causal=True).decode_prefix(s[:, None])[1] == len(s)


@pytest.fixture(scope="module")
def bundle():
    return load_model(shipped_model_path(), bundle=True)


@pytest.mark.parametrize("fps", [15.0, 30.0])
def test_streaming_labels_are_the_whole_recordings(bundle, fps):
    """A generated 80-s conversation with lost stretches (15 fps: resampled to the model's 30), the shipped
    CNN and its online twin: every label decided while the poses arrive equals the whole recording's
    (detect_in_blocks, as the analysis calls it), almost every frame is decided before the end, and the lag
    stays within the context plus the update period and a waiting run."""
    cfg = dataclasses.replace(MotionConfig(), fps=fps, duration_s=80.0,
                              noise=dataclasses.replace(TrackerNoise(), lost_per_min=6.0))
    p = generate_conversation(cfg, seed=1).pose
    n = len(p)
    rows = pose_rows_as_read(np.arange(n), np.arange(n) / fps, p.tracked, p.R, p.t)
    assert (~rows.tracked).sum() > 20
    for mode in ("detector", "online"):
        det = bundle[mode]
        full = np.zeros(n, int)
        for g in detect_in_blocks(det, rows, 120.0, 30.0):
            full[g.start_frame:g.end_frame + 1] = list(det.classes_).index(g.label)
        assert (full > 0).sum() > 50, mode  # events to get right
        s = StreamingLabels(det, every=16)
        got, lag = np.full(n, -1), 0
        for a in range(0, n, 4):
            s.add(rows.select(slice(a, a + 4)))
            before = s.final
            s.update()
            for i in range(before, s.final):
                got[i] = s.label(i)
            s.release(s.final)
            lag = max(lag, s.n - s.final)
        done = got >= 0
        assert done.sum() > 0.95 * n, mode
        np.testing.assert_array_equal(got[done], full[done])
        past, future = det.context_frames()
        assert lag < future * fps / 30 + 2 * 16 + 60, (mode, lag)
