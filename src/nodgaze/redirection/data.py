"""Aligned synthetic pairs for training the redirection net (thesis §6.4.1).

:func:`render_groups` renders groups of one person, lighting, head pose and crop with different gazes
(``nodgaze.synth.eyeimages.render_samples(groups=K)``) and returns the samples with their group ids and the
deterministic segmentation maps (§6.4.2); :class:`RedirectionDataModule` draws ``num_pairs`` training
and ``val_pairs`` validation pairs (validation pairs from held-out groups).
"""

from __future__ import annotations

import lightning as L
import numpy as np
from torch.utils.data import DataLoader

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.data.datamodule import GazePairDataset, refine_images
from nodgaze.synth.eyeimages import render_samples
from nodgaze.synth.eyeimages.effects import EFFECT_KEYS
from nodgaze.core.constraints import SEED, SIZE, BIG, Interval, Options, constrain


@constrain(num_groups=Interval(2, BIG), group_size=Interval(2, 100_000), domain=Options(("synthetic", "real_like")),
           seed=SEED, refine=Options(("none", "histeq", "blur")))
def render_groups(num_groups: int = 300, group_size: int = 10, domain: str = "synthetic", seed: int = 1,
                  refine: str = "none", **render_kwargs) -> tuple[GazeSamples, np.ndarray]:
    """``(samples with .group set, segmentation (N, H, W) uint8)`` of ``num_groups`` groups of ``group_size``.

    ``refine``: ``none``, ``histeq`` (to match MPIIGaze, as the thesis's synthetic pairs, §6.7.5) or
    ``blur`` (:func:`nodgaze.data.datamodule.refine_images`); the segmentation is not refined.
    """
    if int(num_groups) < 2 or int(group_size) < 2:
        raise ConfigError("redirection.data.num_groups", "needs >= 2 groups of >= 2 samples")
    if domain == "real_like":
        render_kwargs.setdefault("num_subjects", int(num_groups))
        render_kwargs["samples_per_subject"] = int(group_size)
        eyes = render_samples(domain=domain, groups=int(group_size), seed=seed, **render_kwargs)
    else:
        eyes = render_samples(num_samples=int(num_groups) * int(group_size), domain=domain, groups=int(group_size),
                              seed=seed, **render_kwargs)
    samples = eyes.samples
    samples.group = np.asarray(eyes.arrays["group"], dtype=np.int64)
    samples.images = refine_images(samples.images, refine)
    return samples, eyes.segmentation()


class RedirectionDataModule(L.LightningDataModule):
    """Pairs of one group: train from the first groups, validation from the last ``val_groups`` groups."""

    _parameter_constraints = {"num_pairs": SIZE, "val_pairs": SIZE, "val_groups": SIZE, "batch_size": Interval(1, 1_000_000),
                              "seed": SEED, "num_workers": Interval(0, 256)}

    def __init__(self, source, num_pairs: int = 3000, val_pairs: int = 256, val_groups: int = 20,
                 batch_size: int = 64, seed: int = 0, num_workers: int = 0):
        super().__init__()
        if int(num_pairs) < 1 or int(val_pairs) < 1:
            raise ConfigError("redirection.data.num_pairs", "num_pairs and val_pairs must be >= 1")
        self.source, self.num_pairs, self.val_pairs = source, int(num_pairs), int(val_pairs)
        self.val_groups, self.batch_size, self.seed, self.num_workers = int(val_groups), int(batch_size), int(seed), int(num_workers)
        self.samples: GazeSamples | None = None
        self.segmentation: np.ndarray | None = None

    def setup(self, stage: str | None = None) -> None:
        if self.samples is not None:
            return
        out = self.source() if callable(self.source) else self.source
        self.samples, self.segmentation = out
        groups = np.unique(self.samples.group[self.samples.group >= 0])
        if len(groups) <= self.val_groups:
            raise ConfigError("redirection.data.val_groups", f"must be below the {len(groups)} groups rendered")
        val_mask = np.isin(self.samples.group, groups[-self.val_groups:])
        self.parts = {}
        for name, mask, n, seed in (("train", ~val_mask, self.num_pairs, self.seed),
                                    ("val", val_mask, self.val_pairs, self.seed + 1)):
            idx = np.flatnonzero(mask)
            sub = self.samples.select(idx)
            self.parts[name] = GazePairDataset(sub, sub.pairs(n, seed), self.segmentation[idx])

    def train_dataloader(self):
        return DataLoader(self.parts["train"], batch_size=self.batch_size, shuffle=True, num_workers=self.num_workers)

    def val_dataloader(self):
        return DataLoader(self.parts["val"], batch_size=self.batch_size, shuffle=False, num_workers=self.num_workers)


# the config check follows render_groups' **render_kwargs to render_samples and the sensor effects
render_groups._forwards_to = ("nodgaze.synth.eyeimages.dataset.render_samples",)
render_groups._forwarded_names = EFFECT_KEYS
