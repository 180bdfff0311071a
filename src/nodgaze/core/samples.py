"""The container every gaze reader and generator returns (conventions: docs/conventions.md)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from nodgaze.core.errors import DataError

NUM_LANDMARKS = 17  # 16 interior-margin (lid) landmarks + iris centre (thesis §5.3)


@dataclass
class GazeSamples:
    """N eye samples as arrays.

    images:        ``(N, H, W)`` uint8 grayscale, or ``(N, H, W, 3)`` uint8 RGB.
    gaze:          ``(N, 2)`` float32 gaze pitch/yaw, radians, in the (normalized) camera frame.
    head:          ``(N, 2)`` float32 head pitch/yaw (face direction, ``rotation_to_head_pitchyaw``).
    subject:       ``(N,)`` int64 subject index (``subject_names[i]`` is its name); -1 if unknown.
    landmarks:     ``(N, 17, 2)`` float32 image coordinates (x right, y down, pixels) of the 16 lid
                   landmarks then the iris centre; NaN where the dataset has none.
    has_gaze:      ``(N,)`` bool: the gaze label may feed a gaze loss.
    has_landmarks: ``(N,)`` bool: the landmarks may feed a landmark loss.
    subject_names: names of the subjects, indexed by ``subject``.
    group:         ``(N,)`` int64 group index (thesis §6.4.1: samples of one group share person, lighting,
                   head pose and crop and differ in gaze); -1 outside groups (the default).
    meta:          free-form strings/numbers (source, domain, ...), copied into reports.
    """

    images: np.ndarray
    gaze: np.ndarray
    head: np.ndarray
    subject: np.ndarray
    landmarks: np.ndarray | None = None
    has_gaze: np.ndarray | None = None
    has_landmarks: np.ndarray | None = None
    subject_names: list[str] = field(default_factory=list)
    meta: dict = field(default_factory=dict)
    group: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.images)
        self.images = np.asarray(self.images)
        if self.images.dtype != np.uint8 or self.images.ndim not in (3, 4):
            raise ValueError(f"images must be uint8 (N, H, W[, 3]), got {self.images.dtype} {self.images.shape}")
        self.gaze = np.asarray(self.gaze, dtype=np.float32).reshape(n, 2)
        self.head = np.asarray(self.head, dtype=np.float32).reshape(n, 2)
        self.subject = np.asarray(self.subject, dtype=np.int64).reshape(n)
        if self.landmarks is None:
            self.landmarks = np.full((n, NUM_LANDMARKS, 2), np.nan, dtype=np.float32)
        self.landmarks = np.asarray(self.landmarks, dtype=np.float32).reshape(n, NUM_LANDMARKS, 2)
        if self.has_gaze is None:
            self.has_gaze = np.isfinite(self.gaze).all(axis=1)
        if self.has_landmarks is None:
            self.has_landmarks = np.isfinite(self.landmarks).all(axis=(1, 2))
        self.has_gaze = np.asarray(self.has_gaze, dtype=bool).reshape(n)
        self.has_landmarks = np.asarray(self.has_landmarks, dtype=bool).reshape(n)
        self.group = (np.full(n, -1, dtype=np.int64) if self.group is None
                      else np.asarray(self.group, dtype=np.int64).reshape(n))
        if not self.subject_names and n:
            self.subject_names = [str(i) for i in range(int(self.subject.max()) + 1)]

    def __len__(self) -> int:
        return len(self.images)

    @property
    def image_shape(self) -> tuple[int, int]:
        return int(self.images.shape[1]), int(self.images.shape[2])

    def select(self, index) -> "GazeSamples":
        """A subset by boolean mask or integer index (subject names and meta kept)."""
        index = np.asarray(index)
        arrays = {f.name: getattr(self, f.name)[index] for f in fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}
        return GazeSamples(**arrays, subject_names=list(self.subject_names), meta=dict(self.meta))

    @staticmethod
    def concatenate(parts: list["GazeSamples"]) -> "GazeSamples":
        """Concatenate sample sets; subject indices are re-based so that names stay unique per part."""
        if not parts:
            raise ValueError("nothing to concatenate")
        names: list[str] = []
        subjects = []
        for p in parts:
            subjects.append(np.where(p.subject >= 0, p.subject + len(names), -1))
            names.extend(p.subject_names)
        cat = lambda k: np.concatenate([getattr(p, k) for p in parts])  # noqa: E731
        return GazeSamples(images=cat("images"), gaze=cat("gaze"), head=cat("head"),
                           subject=np.concatenate(subjects), landmarks=cat("landmarks"),
                           has_gaze=cat("has_gaze"), has_landmarks=cat("has_landmarks"),
                           subject_names=names, meta=dict(parts[0].meta), group=_rebased_groups(parts))

    def pairs(self, num_pairs: int, seed: int = 0) -> np.ndarray:
        """``(num_pairs, 2)`` indices ``(i, j)``, ``i != j``, of two samples of one group (thesis §6.4.1:
        the aligned pairs of gaze redirection), drawn uniformly over groups then members, seeded."""
        ids, inverse = np.unique(self.group, return_inverse=True)
        members = [np.flatnonzero(inverse == k) for k in range(len(ids))]
        members = [m for k, m in enumerate(members) if ids[k] >= 0 and len(m) >= 2]
        if not members:
            raise DataError(self.meta.get("source", "samples"), "no group with two or more samples to pair")
        rng = np.random.default_rng(seed)
        g = rng.integers(len(members), size=int(num_pairs))
        out = np.empty((int(num_pairs), 2), dtype=np.int64)
        for k, gi in enumerate(g):
            out[k] = rng.choice(members[gi], size=2, replace=False)
        return out

    def save_npz(self, path) -> None:
        np.savez_compressed(path, images=self.images, gaze=self.gaze, head=self.head, subject=self.subject,
                            landmarks=self.landmarks, has_gaze=self.has_gaze, has_landmarks=self.has_landmarks,
                            subject_names=np.array(self.subject_names, dtype=str))

    @staticmethod
    def load_npz(path) -> "GazeSamples":
        try:
            z = np.load(path, allow_pickle=False)
            return GazeSamples(images=z["images"], gaze=z["gaze"], head=z["head"], subject=z["subject"],
                               landmarks=z["landmarks"], has_gaze=z["has_gaze"],
                               has_landmarks=z["has_landmarks"], subject_names=[str(s) for s in z["subject_names"]])
        except (OSError, KeyError, ValueError) as e:
            raise DataError(path, f"not a readable GazeSamples cache ({e})") from e


def _rebased_groups(parts: list["GazeSamples"]) -> np.ndarray:
    """Group ids of concatenated parts, offset so that groups of different parts never merge."""
    out, offset = [], 0
    for p in parts:
        out.append(np.where(p.group >= 0, p.group + offset, -1))
        offset += int(p.group.max()) + 1 if len(p.group) and p.group.max() >= 0 else 0
    return np.concatenate(out)
