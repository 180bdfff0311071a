"""A detector's per-frame labels decided while the recording's poses arrive (the analysis's inline video).

The offline events of a recording (:func:`nodgaze.nod.detector.detect_in_blocks` on its whole pose CSV)
are final for a frame long before the recording ends: a frame's margin depends on a bounded stretch of
poses around it (:meth:`context_frames` of the detector: the temporal CNN's receptive field, 60 frames each
side at the model rate, or the SVM features' window, plus the relative transform's gap and a bridged gap),
and the decoder then needs (:meth:`nodgaze.nod.decoding.Decoder.decode_prefix`) the forward half of its
smoothing window, the end of any open run above ``threshold_off`` that has not reached ``threshold_on`` (the
hysteresis: no bounded lag in principle; the run's length is the lag) and the end of a label run shorter
than the minimum length. :class:`StreamingLabels` computes the margins of new frames every ``every`` frames
on a trailing window of poses (the past context, the new frames and the future context), keeps the margins
from the last frame that no run crosses, and hands out each frame's label once it is final.

The labels are those of one call on the whole recording wherever the margins computed on the window equal
the whole recording's — exactly in the arithmetic, to rounding in practice (a different length of the
network's input, the resampling grid of a recording not at the model rate starting at the window's first
frame): a label can then differ only where a margin lies within rounding of a threshold. The analysis
compares the labels it drew with the final events and writes the video again when one differs.
"""

from __future__ import annotations

import math

import numpy as np

from nodgaze.nod.features import sequence_fps
from nodgaze.posedata.pose_csv import PoseSequence

__all__ = ["StreamingLabels"]


class StreamingLabels:
    """Per-frame labels (0 none, ``c`` for ``det.classes_[c]``) of ``det`` (a
    :class:`~nodgaze.nod.detector.NodDetector` or :class:`~nodgaze.nod.temporal.TemporalNodDetector`,
    offline or causal) on a recording whose poses are added in order (:meth:`add`, the rows as the pose CSV
    holds them: :func:`nodgaze.posedata.pose_csv.pose_rows_as_read`). :meth:`update` decides what it can;
    ``final`` frames have their label, read with :meth:`label` until :meth:`release`."""

    def __init__(self, det, every: int = 32):
        self.det, self.every = det, max(int(every), 1)
        self.decoder = det.decoder()
        self.model_fps = float(getattr(det, "fps", 30.0))
        self._rows: list[PoseSequence] = []  # pose rows from frame self._p0 on, in chunks
        self._p0 = 0
        self.n = 0  # rows added
        self._m_done = 0  # frames whose margins are computed
        self._margins: np.ndarray | None = None  # (frames, classes) from frame self._m0 on
        self._m0 = 0
        self.rate_ratio = 1.0
        self.final = 0  # frames with a final label
        self._labels = np.zeros(0, np.int8)  # labels of frames self._l0 .. self.final - 1
        self._l0 = 0
        self._origin: float | None = None
        self.margin_frames = 0  # margins computed, window frames included (the cost: docs/analysis.md)

    def add(self, rows: PoseSequence) -> None:
        """The next rows of the recording (frames ``n, n + 1, ...``)."""
        if len(rows):
            if self._origin is None:  # a recording not at the model rate is resampled on its own grid
                self._origin = float(rows.time_s[0])
            self._rows.append(rows)
            self.n += len(rows)

    def _context(self, time_s: np.ndarray) -> tuple[int, int]:
        """The detector's past and future context in frames of this recording (its rate from ``time_s``)."""
        rate = sequence_fps(time_s, self.model_fps) if len(time_s) > 1 else self.model_fps
        past, future = self.det.context_frames()
        scale = rate / self.model_fps
        return math.ceil(past * scale) + 2, math.ceil(future * scale) + 2  # + the resampling's neighbours

    def _window(self, a: int, b: int) -> PoseSequence:
        rows = self._rows[0] if len(self._rows) == 1 else _concat(self._rows)
        self._rows = [rows]
        return rows.select(slice(a - self._p0, b - self._p0))

    def update(self, force: bool = False) -> int:
        """Margins of the frames whose future context has arrived (every ``every`` frames, or now with
        ``force``), then the labels that no later frame can change; returns ``final``."""
        if not self._rows:
            return self.final
        head = self._window(self._p0, self.n)
        past, future = self._context(head.time_s)
        end = self.n - future
        if end - self._m_done < (1 if force else self.every):
            return self.final
        a = max(self._m_done - past, 0)
        seq = self._window(a, self.n)
        bank = self.det.bank(seq, self._origin)
        M = np.asarray(self.det.margins(seq, bank), dtype=np.float64)
        if M.ndim == 1:
            M = M[:, None]
        self.rate_ratio = float(getattr(bank, "rate_ratio", 1.0))
        self.margin_frames += len(seq)
        new = M[self._m_done - a:end - a]
        self._margins = new if self._margins is None else np.concatenate([self._margins, new])
        self._m_done = end
        lab, fin, cut = self.decoder.decode_prefix(self._margins, self.rate_ratio)
        top = self._m0 + fin
        if top > self.final:
            self._labels = np.concatenate([self._labels, lab[self.final - self._m0:fin].astype(np.int8)])
            self.final = top
        self._margins, self._m0 = self._margins[cut:], self._m0 + cut
        keep = max(self._m_done - past, 0)  # the next window's first frame
        if keep > self._p0:
            self._rows = [self._window(keep, self.n)]
            self._p0 = keep
        return self.final

    def label(self, i: int) -> int:
        """The final label of frame ``i`` (``release``d frames and frames not yet final: ``IndexError``)."""
        if not self._l0 <= i < self.final:
            raise IndexError(f"frame {i}: labels are known for frames {self._l0}..{self.final - 1}")
        return int(self._labels[i - self._l0])

    def release(self, upto: int) -> None:
        """Forget the labels of frames before ``upto`` (memory stays bounded)."""
        upto = min(max(int(upto), self._l0), self.final)
        self._labels = self._labels[upto - self._l0:]
        self._l0 = upto


def _concat(parts: list[PoseSequence]) -> PoseSequence:
    gaze = None if any(p.gaze is None for p in parts) else np.concatenate([p.gaze for p in parts])
    return PoseSequence(np.concatenate([p.frame for p in parts]), np.concatenate([p.time_s for p in parts]),
                        np.concatenate([p.tracked for p in parts]), np.concatenate([p.R for p in parts]),
                        np.concatenate([p.t for p in parts]), parts[0].name, gaze)
