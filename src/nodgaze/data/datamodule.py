"""Lightning DataModule over any :class:`~nodgaze.core.GazeSamples` source, split by subject.

Batches are dicts: ``image (B, C, H, W)`` float in [0, 1], ``gaze (B, 2)``, ``head (B, 2)`` (pitch/yaw
radians, docs/conventions.md), ``landmarks (B, 17, 2)`` pixels (NaN where absent), ``has_gaze (B,)``,
``has_landmarks (B,)`` (which losses a sample feeds, thesis §5.6.4), ``subject (B,)``.

Protocols (config ``data.protocol``), all subject-disjoint:

- ``random``: ``val_subjects`` / ``test_subjects`` counts (seeded) or names;
- ``loso``: leave one subject out, the ``fold``-th subject (sorted names) is the test set (MPIIGaze
  15-fold, thesis §6.6.2; Eyediap person-independent, §5.7.1); sweep with ``-m data.fold=0,1,...``;
- ``kfold``: the sorted subjects in ``num_folds`` contiguous groups, group ``fold`` is the test set
  (UTMultiview 3-fold as Sugano et al. 2014, §5.7.1; ColumbiaGaze 5-fold, §6.6.2);
- ``test_only``: every subject in the test split (evaluation-only sets such as GI4E, §5.7.4).

``test_source`` reads the test split with other settings (Eyediap: train SP-CS, test SP-CS + MP-CS;
UTMultiview: train on ``synth``, test on ``test``); subjects are matched by name across the sources.
Mixed batches (thesis §5.6.4): with a ``synthetic`` source each training batch holds ``mix_m`` real and
``mix_m`` synthetic samples; real samples feed ``real_feeds`` losses, synthetic ones ``synthetic_feeds``
(default: gaze loss on real only, landmark loss on synthetic only); the synthetic images are refined
(``refine``: ``histeq`` for UTMultiview, ``blur`` for Eyediap, §5.7.2).

Several processes (``trainer=ddp``, docs/scaling.md): every loader is a plain ``sampler=`` loader, so
Lightning's ``use_distributed_sampler`` shards it by rank — the training permutation
(:class:`EpochShuffleSampler`) and the mixed batches alike: :class:`MixedBatchSampler` yields whole
batches (lists of indices, the loader runs with ``batch_size=None``), and Lightning's
``DistributedSamplerWrapper`` hands each rank its own batches, each still ``mix_m`` real + ``mix_m``
synthetic (a custom *batch* sampler would not be sharded by Lightning).
"""

from __future__ import annotations

import logging
from typing import Callable, Sequence

import cv2
import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Sampler

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.core.tensors import images_to_tensor
from nodgaze.core.constraints import SEED, Interval, Options

log = logging.getLogger(__name__)


class GazeTorchDataset(Dataset):
    """A torch view of :class:`GazeSamples` (images converted once, to float32 in [0, 1])."""

    def __init__(self, samples: GazeSamples):
        self.samples = samples
        self.images = images_to_tensor(samples.images)
        self.gaze = torch.from_numpy(samples.gaze)
        self.head = torch.from_numpy(samples.head)
        self.landmarks = torch.from_numpy(samples.landmarks)
        self.has_gaze = torch.from_numpy(samples.has_gaze)
        self.has_landmarks = torch.from_numpy(samples.has_landmarks)
        self.subject = torch.from_numpy(samples.subject)

    def __len__(self) -> int:
        return len(self.samples)

    KEYS = ("images", "gaze", "head", "landmarks", "has_gaze", "has_landmarks", "subject")

    def __getitem__(self, i) -> dict:
        """One sample (an int) or a whole batch (a list of indices: the tensors stacked in that order)."""
        return {"image": self.images[i], "gaze": self.gaze[i], "head": self.head[i],
                "landmarks": self.landmarks[i], "has_gaze": self.has_gaze[i],
                "has_landmarks": self.has_landmarks[i], "subject": self.subject[i]}


class _ConcatGazeDataset(GazeTorchDataset):
    """Several :class:`GazeTorchDataset` end to end (real then synthetic), indexable by a list of indices
    like its parts (a ``ConcatDataset`` is not): the mixed batches are fetched whole."""

    def __init__(self, parts: Sequence[GazeTorchDataset]):  # not GazeTorchDataset.__init__: the parts hold the tensors
        for k in self.KEYS:
            setattr(self, k, torch.cat([getattr(p, k) for p in parts]))
        self.samples = None

    def __len__(self) -> int:
        return len(self.gaze)


def split_subjects(subjects: Sequence[int], val_subjects: int | Sequence, test_subjects: int | Sequence,
                   names: Sequence[str], seed: int) -> tuple[list[int], list[int], list[int]]:
    """Disjoint train/val/test subject index lists.

    ``val_subjects`` / ``test_subjects``: a count (drawn from a seeded permutation) or explicit subject
    names. No subject is ever in two splits.
    """
    uniq = sorted(int(s) for s in set(subjects) if s >= 0)

    def resolve(spec, pool, key):
        if isinstance(spec, int):
            if spec < 0 or spec >= len(pool):
                raise ConfigError(key, f"needs 0 <= n < {len(pool)} (available subjects), got {spec}")
            return pool[len(pool) - spec:] if spec else []
        wanted = [str(s) for s in spec]
        idx = [i for i in pool if names[i] in wanted]
        missing = sorted(set(wanted) - {names[i] for i in idx})
        if missing:
            raise ConfigError(key, f"unknown subjects {missing}; available: {[names[i] for i in pool]}")
        return idx

    rng = np.random.default_rng(seed)
    pool = [uniq[i] for i in rng.permutation(len(uniq))]
    test = resolve(test_subjects, pool, "data.test_subjects")
    pool = [s for s in pool if s not in test]
    val = resolve(val_subjects, pool, "data.val_subjects")
    train = [s for s in pool if s not in val]
    if not train:
        raise ConfigError("data.val_subjects", "no subject left for training")
    return sorted(train), sorted(val), sorted(test)


PROTOCOLS = ("random", "loso", "kfold", "test_only")
FEEDS = ("gaze", "landmarks")


def protocol_test_names(names: Sequence[str], protocol: str, fold: int | None, num_folds: int | None) -> list[str]:
    """The test subjects (names) of fold ``fold`` under ``loso`` / ``kfold`` (sorted names, module docstring)."""
    names = sorted(set(str(n) for n in names))
    if protocol == "loso":
        num_folds = len(names)
        groups = [[n] for n in names]
    elif protocol == "kfold":
        if num_folds is None or int(num_folds) < 2 or int(num_folds) > len(names):
            raise ConfigError("data.num_folds", f"kfold needs 2 <= num_folds <= {len(names)} subjects, got {num_folds}")
        num_folds = int(num_folds)
        groups = [list(g) for g in np.array_split(np.array(names, dtype=object), num_folds)]
    else:
        raise ConfigError("data.protocol", f"must be one of {list(PROTOCOLS)}, got {protocol!r}")
    if fold is None or not 0 <= int(fold) < num_folds:
        raise ConfigError("data.fold", f"must be in 0..{num_folds - 1} for {protocol} over {len(names)} subjects, got {fold}")
    return [str(n) for n in groups[int(fold)]]


def refine_images(images: np.ndarray, method: str, blur_sigma: float = 1.0) -> np.ndarray:
    """Synthetic-to-real refinement (thesis §5.7.2): ``none``, ``histeq`` (grayscale histogram
    equalisation, for UTMultiview) or ``blur`` (Gaussian, ``blur_sigma`` pixels, for Eyediap)."""
    if method in (None, "none"):
        return images
    if method == "histeq":
        if images.ndim != 3:
            raise ConfigError("data.refine", "histeq needs grayscale images")
        return np.stack([cv2.equalizeHist(im) for im in images])
    if method == "blur":
        if blur_sigma <= 0:
            raise ConfigError("data.blur_sigma", f"must be positive, got {blur_sigma}")
        return np.stack([cv2.GaussianBlur(im, (0, 0), float(blur_sigma)) for im in images])
    raise ConfigError("data.refine", f"must be none, histeq or blur, got {method!r}")


def _tag(samples: GazeSamples, feeds, key: str) -> GazeSamples:
    feeds = [str(f) for f in feeds]
    bad = [f for f in feeds if f not in FEEDS]
    if bad:
        raise ConfigError(key, f"losses must be among {list(FEEDS)}, got {feeds}")
    s = samples.select(np.arange(len(samples)))
    s.has_gaze = s.has_gaze & ("gaze" in feeds) & np.isfinite(s.gaze).all(1)
    s.has_landmarks = s.has_landmarks & ("landmarks" in feeds) & np.isfinite(s.landmarks).all((1, 2))
    return s


class MixedBatchSampler(Sampler):
    """Batches of ``m`` indices into ``[0, n_real)`` then ``m`` into ``[n_real, n_real + n_synthetic)``.

    One epoch is one pass over the real samples (shuffled); synthetic samples are drawn without
    replacement from a reshuffled cycle. Deterministic from ``seed`` and the epoch count. Each item is a
    whole batch (a list of indices): used as the ``sampler`` of a ``batch_size=None`` loader, so that under
    DDP Lightning's ``DistributedSamplerWrapper`` gives each rank a disjoint share of the batches.
    """

    def __init__(self, n_real: int, n_synthetic: int, m: int, seed: int = 0):
        if n_real <= 0 or n_synthetic <= 0 or m <= 0:
            raise ConfigError("data.mix_m", f"needs real and synthetic samples and m > 0 (got {n_real}, {n_synthetic}, {m})")
        self.n_real, self.n_synthetic, self.m, self.seed = n_real, n_synthetic, m, seed
        self.epoch = 0

    def __len__(self) -> int:
        return max(1, self.n_real // self.m)

    def set_epoch(self, epoch: int) -> None:
        """Called by Lightning before each epoch, so a resumed run draws the same batches."""
        self.epoch = int(epoch)

    @property
    def sampler(self) -> "MixedBatchSampler":
        """Lightning calls ``set_epoch`` on ``batch_sampler.sampler``, not on the batch sampler: this one."""
        return self

    def __iter__(self):
        rng = np.random.default_rng([self.seed, self.epoch])
        self.epoch += 1
        real = rng.permutation(self.n_real)
        synth = np.concatenate([rng.permutation(self.n_synthetic) for _ in range(len(self) * self.m // self.n_synthetic + 1)])
        for b in range(len(self)):
            r = real[b * self.m:(b + 1) * self.m]
            sy = synth[b * self.m:b * self.m + len(r)] + self.n_real
            yield [int(i) for i in np.concatenate([r, sy])]


class EpochShuffleSampler(Sampler):
    """A permutation of ``range(n)`` per epoch from ``(seed, epoch)``, independent of the global RNG.

    Lightning calls :meth:`set_epoch` before each epoch, so a run resumed from a checkpoint sees the same
    order as one that was never interrupted.
    """

    def __init__(self, n: int, seed: int = 0):
        self.n, self.seed, self.epoch = int(n), int(seed), 0

    def __len__(self) -> int:
        return self.n

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __iter__(self):
        rng = np.random.default_rng([self.seed, self.epoch, 1])
        self.epoch += 1
        return iter(int(i) for i in rng.permutation(self.n))


class GazeDataModule(L.LightningDataModule):
    """Subject-disjoint train/val/test splits over a GazeSamples source (protocols: module docstring).

    ``source``: a callable returning GazeSamples (Hydra ``_partial_: true`` config of a reader or
    generator), called once in :meth:`setup`; ``test_source`` likewise for the test split (optional);
    ``synthetic``: the auxiliary synthetic source of mixed batches, used when ``mix`` is true (or None).
    ``val_from``: ``source`` (validation subjects read like training, e.g. Eyediap's training sessions) or
    ``test_source`` (read like the test split, e.g. UnityEyes' fixed evaluation crops).
    ``root`` and ``on_error``: the data root and the bad-record policy the sources read with (the config
    hands them to the sources by interpolation); kept for the record. Any other keyword is an error
    naming it (``data.<key>``) and the parameters allowed.
    """

    _parameter_constraints = {
        "protocol": Options(("random", "loso", "kfold", "test_only")), "refine": Options(("none", "histeq", "blur")),
        "val_from": Options(("source", "test_source")), "on_error": Options(("raise", "skip")),
        "real_feeds": Options(("gaze", "landmarks")), "synthetic_feeds": Options(("gaze", "landmarks")),
        "val_subjects": Interval(0, 100_000), "test_subjects": Interval(0, 100_000), "split_seed": SEED,
        "batch_size": Interval(1, 1_000_000), "num_workers": Interval(0, 256), "fold": Interval(0, 100_000),
        "num_folds": Interval(2, 100_000), "mix_m": Interval(1, 1_000_000), "blur_sigma": Interval(0, 100, lo_open=True),
    }

    def __init__(self, source: Callable[[], GazeSamples], val_subjects: int | Sequence = 2,
                 test_subjects: int | Sequence = 3, split_seed: int = 0, batch_size: int = 64,
                 num_workers: int = 0, pin_memory: bool = False, protocol: str = "random",
                 fold: int | None = None, num_folds: int | None = None,
                 test_source: Callable[[], GazeSamples] | None = None,
                 synthetic: Callable[[], GazeSamples] | None = None, mix: bool | None = None,
                 mix_m: int | None = None,
                 real_feeds: Sequence[str] = ("gaze",), synthetic_feeds: Sequence[str] = ("landmarks",),
                 refine: str = "none", blur_sigma: float = 1.0, val_from: str = "source",
                 root: str | None = None, on_error: str = "raise"):
        super().__init__()
        if on_error not in ("raise", "skip"):
            raise ConfigError("data.on_error", f"must be 'raise' or 'skip', got {on_error!r}")
        self.root, self.on_error = root, on_error
        if batch_size <= 0:
            raise ConfigError("data.batch_size", f"must be positive, got {batch_size}")
        if val_from not in ("source", "test_source"):
            raise ConfigError("data.val_from", f"must be 'source' or 'test_source', got {val_from!r}")
        if protocol not in PROTOCOLS:
            raise ConfigError("data.protocol", f"must be one of {list(PROTOCOLS)}, got {protocol!r}")
        self.source = source
        self.test_source = test_source
        # a configured synthetic source is used only with mix (default: whenever one is given)
        self.synthetic = synthetic if (mix is None or mix) else None
        if mix and synthetic is None:
            raise ConfigError("data.synthetic", "data.mix=true needs a synthetic source")
        self.val_subjects = val_subjects
        self.test_subjects = test_subjects
        self.split_seed = split_seed
        self.batch_size = batch_size
        self.num_workers = num_workers
        self.pin_memory = pin_memory
        self.protocol = protocol
        self.fold = fold
        self.num_folds = num_folds
        self.mix_m = mix_m
        self.real_feeds = list(real_feeds)
        self.synthetic_feeds = list(synthetic_feeds)
        self.refine = refine
        self.blur_sigma = blur_sigma
        self.val_from = val_from
        self.samples: GazeSamples | None = None
        self.test_samples: GazeSamples | None = None
        self.synthetic_samples: GazeSamples | None = None
        self.splits: dict[str, GazeSamples] = {}
        self.split_subject_names: dict[str, list[str]] = {}

    @staticmethod
    def _load(src) -> GazeSamples:
        return src() if callable(src) else src

    def _split_names(self, names: list[str]) -> tuple[list[str], list[str], list[str]]:
        if self.protocol == "test_only":
            return [], [], list(names)
        test = self.test_subjects
        if self.protocol != "random":
            test = protocol_test_names(names, self.protocol, self.fold, self.num_folds)
        idx_train, idx_val, idx_test = split_subjects(range(len(names)), self.val_subjects, test, names,
                                                      self.split_seed)
        return ([names[i] for i in idx_train], [names[i] for i in idx_val], [names[i] for i in idx_test])

    @staticmethod
    def _by_names(s: GazeSamples, wanted: list[str]) -> GazeSamples:
        ids = [i for i, n in enumerate(s.subject_names) if n in set(wanted)]
        return s.select(np.isin(s.subject, ids))

    def setup(self, stage: str | None = None) -> None:
        if self.samples is not None:
            return
        self.samples = s = self._load(self.source)
        t = self.test_samples = self._load(self.test_source) if self.test_source is not None else None
        present = {s.subject_names[i] for i in set(s.subject.tolist()) if i >= 0}
        if t is not None:
            present |= {t.subject_names[i] for i in set(t.subject.tolist()) if i >= 0}
        for src in (s, t):
            if src is not None and src.meta.get("num_skipped"):
                log.warning("%s: %d bad records skipped (data.on_error=skip), e.g. %s", src.meta.get("dataset", "data"),
                            src.meta["num_skipped"], (src.meta.get("skipped") or ["?"])[0])
        names = sorted(present)
        train, val, test = self._split_names(names)
        self.split_subject_names = {"train": train, "val": val, "test": test}
        val_src = t if (t is not None and self.val_from == "test_source") else s
        self.splits = {"train": self._by_names(s, train), "val": self._by_names(val_src, val),
                       "test": self._by_names(t if t is not None else s, test)}
        for name, ids in self.split_subject_names.items():
            log.info("%s: %d samples from subjects %s", name, len(self.splits[name]), ids)
        if not len(self.splits["test"]):
            raise ConfigError("data.fold", f"test subjects {test} have no samples in the test source")
        if self.synthetic is not None:
            self._setup_mixed()
        else:
            self._datasets = {k: GazeTorchDataset(v) for k, v in self.splits.items()}

    def _setup_mixed(self) -> None:
        syn = self._load(self.synthetic)
        real = self.splits["train"]
        if syn.images.shape[1:] != real.images.shape[1:]:
            raise ConfigError("data.synthetic", f"synthetic images {syn.images.shape[1:]} differ from real {real.images.shape[1:]}")
        syn = syn.select(np.arange(len(syn)))
        syn.images = refine_images(syn.images, self.refine, self.blur_sigma)
        syn.subject_names = [f"synthetic/{n}" for n in syn.subject_names]
        self.synthetic_samples = _tag(syn, self.synthetic_feeds, "data.synthetic_feeds")
        self.splits["train"] = _tag(real, self.real_feeds, "data.real_feeds")
        self._datasets = {k: GazeTorchDataset(v) for k, v in self.splits.items()}
        self._datasets["train"] = _ConcatGazeDataset([self._datasets["train"],
                                                      GazeTorchDataset(self.synthetic_samples)])
        m = int(self.mix_m) if self.mix_m else max(1, self.batch_size // 2)
        self._mixed_sampler = MixedBatchSampler(len(self.splits["train"]), len(self.synthetic_samples), m,
                                                self.split_seed)

    def _loader(self, split: str, shuffle: bool) -> DataLoader:
        ds = self._datasets[split]
        # a private generator: creating an iterator never draws from the global RNG (resumable runs)
        common = dict(num_workers=self.num_workers, pin_memory=self.pin_memory,
                      persistent_workers=self.num_workers > 0,
                      generator=torch.Generator().manual_seed(int(self.split_seed)))
        if split == "train" and self.synthetic is not None:
            # whole batches from the sampler (batch_size=None): Lightning can shard it by rank (module docstring)
            return DataLoader(ds, sampler=self._mixed_sampler, batch_size=None, **common)
        sampler = EpochShuffleSampler(len(ds), self.split_seed) if shuffle else None
        return DataLoader(ds, batch_size=self.batch_size, sampler=sampler,
                          drop_last=shuffle and len(ds) > self.batch_size, **common)

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", True)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val" if len(self._datasets["val"]) else "test", False)

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", False)


class GazePairDataset(Dataset):
    """Aligned pairs ``(i, j)`` of one group (thesis §6.4.1; :meth:`GazeSamples.pairs`) as torch items.

    Item: ``image``/``target (C, H, W)`` in [0, 1], ``head``/``target_head (2,)``, ``gaze (2,)`` of the input, ``dg (2,)`` = gaze_j - gaze_i
    (the redirection angle, radians), and with ``segmentation (N, H, W)`` class maps (0 skin, 1 sclera,
    2 iris+pupil, :mod:`nodgaze.eyes.segmentation`) ``seg``/``target_seg (3, H, W)`` one-hot.
    """

    def __init__(self, samples: GazeSamples, pairs: np.ndarray, segmentation: np.ndarray | None = None):
        self.base = GazeTorchDataset(samples)
        self.pairs = torch.as_tensor(np.asarray(pairs, dtype=np.int64).reshape(-1, 2))
        self.seg = None
        if segmentation is not None:
            seg = torch.as_tensor(np.asarray(segmentation, dtype=np.int64))
            self.seg = torch.nn.functional.one_hot(seg, 3).permute(0, 3, 1, 2).float()

    def __len__(self) -> int:
        return len(self.pairs)

    def __getitem__(self, k: int) -> dict:
        i, j = int(self.pairs[k, 0]), int(self.pairs[k, 1])
        b = self.base
        item = {"image": b.images[i], "target": b.images[j], "head": b.head[i], "target_head": b.head[j],
                "dg": b.gaze[j] - b.gaze[i], "gaze": b.gaze[i]}
        if self.seg is not None:
            item["seg"], item["target_seg"] = self.seg[i], self.seg[j]
        return item
