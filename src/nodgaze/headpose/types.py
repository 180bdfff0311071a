"""Data passed between the RGB-D sources, the HeadFusion tracker and the metrics (thesis §3).

Shared contract of ``nodgaze.headpose``: readers and the synthetic generator yield :class:`RGBDFrame`s
inside a :class:`RGBDSequence`; the tracker returns one :class:`FrameResult` per frame. Poses follow
docs/conventions.md: ``X_cam = R_cam_head @ X_head + t_cam_head``, head frame = the SFM 3DMM's, millimetres, the
camera being the RGB camera (depth registered to it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Sequence

import numpy as np


@dataclass
class RGBDFrame:
    """One registered RGB-D frame.

    rgb:   ``(H, W, 3)`` uint8, RGB order.
    depth: ``(H, W)`` float32 millimetres in the RGB camera's pixel grid; 0 = no measurement.
    K:     ``(3, 3)`` intrinsics of the RGB camera.
    landmarks_2d: optional ``(68, 2)`` ground-truth iBUG landmarks in pixels (synthetic data only; an
           oracle detector with noise may use them).
    """

    index: int
    time_s: float
    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    landmarks_2d: np.ndarray | None = None
    source: str = ""


@dataclass
class Segment:
    """An annotated interval of frames, end inclusive (``label``: "occlusion", "speaking", ...)."""

    start: int
    end: int
    label: str

    def contains(self, frame: int) -> bool:
        return self.start <= frame <= self.end


@dataclass
class RGBDSequence:
    """A sequence of frames with optional ground truth.

    frames: a sequence (list or lazily loading object with ``__len__``/``__getitem__``) of RGBDFrame.
    gt_R, gt_t: optional ``(N, 3, 3)``, ``(N, 3)`` ground-truth ``R_cam_head, t_cam_head`` per frame
        (NaN rows where unknown), already aligned to the SFM head frame (see the reader's docstring for
        the alignment protocol).
    segments: occlusion / speaking annotations.
    """

    name: str
    frames: Sequence[RGBDFrame]
    gt_R: np.ndarray | None = None
    gt_t: np.ndarray | None = None
    segments: list[Segment] = field(default_factory=list)
    fps: float = 30.0

    def __len__(self) -> int:
        return len(self.frames)

    def __iter__(self) -> Iterator[RGBDFrame]:
        for i in range(len(self.frames)):
            yield self.frames[i]

    def in_segment(self, label: str) -> np.ndarray:
        """Boolean mask ``(N,)`` of frames inside any segment with ``label``."""
        idx = np.array([f for f in range(len(self))])
        mask = np.zeros(len(self), dtype=bool)
        for s in self.segments:
            if s.label == label:
                mask |= (idx >= s.start) & (idx <= s.end)
        return mask


@dataclass
class FrameResult:
    """The tracker's output for one frame (``tracked`` False = lost; R, t are then NaN)."""

    index: int
    time_s: float
    tracked: bool
    R_cam_head: np.ndarray
    t_cam_head: np.ndarray
    landmarks_2d: np.ndarray | None = None
    timings_ms: dict = field(default_factory=dict)  # "klt", "icp", "reconstruction", "detection", ...
    status: str = ""  # "init", "tracked", "lost", "redetected", "no_face", "bad_frame: ..."
