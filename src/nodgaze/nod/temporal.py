"""A learned contrast beyond the thesis: a small temporal CNN over the relative-rotation signals.

The SVMs of §4.4.3 see a fixed 31-frame window through its DFT magnitudes (eq. 4.5-4.9). Here a 1-D
convolutional network reads the **same per-frame signals before the DFT** — the Euler angles of the
relative transform ``R_{t-m,t}`` (eq. 4.4; roll, pitch, yaw in degrees) and the log-scaled rotation-axis
distance (eq. 4.10-4.11) — and learns its own filters: four dilated convolutions (kernel 9, dilations
1, 2, 4, 8: a 121-frame receptive field, 4 s at 30 fps), 32 channels, ReLU, then a per-frame linear
layer to none / nod / shake. Trained as a :class:`lightning.LightningModule` with Adam on random
256-frame crops, cross-entropy on the frames the SVMs train on (obvious gestures, transition frames
around onsets and offsets and subtle gestures ignored, §4.5.6), classes weighted by inverse frequency;
amplitude-scaling augmentation (x 0.6-1.6 on the angles) is optional (``augment``). CPU, a couple of
minutes.

:class:`TemporalNodDetector` has the interface of :class:`~nodgaze.nod.detector.NodDetector` that the
protocols use (``fit``, ``bank``, ``margins``, ``decoder``, ``predict``, ``detect``); margins are logit
differences, decoded by the same :class:`~nodgaze.nod.decoding.Decoder`. Sequences at other frame rates
are resampled to ``fps`` like the SVM features.
"""

from __future__ import annotations

import inspect
from typing import NamedTuple

import lightning as L
import numpy as np
import torch.nn as nn
import torch

from nodgaze.nod.detector import NodDetector, frame_labels, training_mask
from nodgaze.posedata.pose_csv import Gesture
from nodgaze.nod.decoding import Decoder
from nodgaze.nod.features import (axis_distance, bridge_gaps, relative_euler, relative_transform, resample_pose,
                                  sequence_fps)
from nodgaze.nod.metrics import mask_to_intervals

__all__ = ["relrot_signals", "TemporalBank", "TemporalNodDetector", "build_net"]

CHANNELS = 4


def relrot_signals(R, t, tracked, m: int = 3, max_gap: int = 3, eps: float = 1e-4, d_max: float = 1000.0):
    """Per-frame ``(N, 4)`` [relative roll, pitch, yaw (deg), log1p(axis distance / 10 mm)] and ``valid (N,)``."""
    R, t, _ = bridge_gaps(R, t, tracked, max_gap)
    R_rel, T_rel = relative_transform(R, t, m)
    ok = np.isfinite(R_rel).all(axis=(1, 2))
    ang = np.degrees(relative_euler(np.where(np.isfinite(R_rel), R_rel, 0.0)))
    d = axis_distance(R_rel, T_rel, eps, d_max)
    X = np.concatenate([ang, np.log1p(np.nan_to_num(d, nan=0.0) / 10.0)[:, None]], axis=1)
    X[~ok] = 0.0
    return X.astype(np.float32), ok


class TemporalBank(NamedTuple):
    X: np.ndarray          # (N, 4) signals at the model rate
    valid: np.ndarray      # (N,) at the model rate
    index: np.ndarray      # (N_seq,) model-rate index of each original frame
    rate_ratio: float


def build_net(channels: int = 32, n_classes: int = 3, causal: bool = False):
    """The network: centred convolutions (offline), or left-padded ones (``causal``: the output at frame t
    depends on frames <= t only — the online twin; a 121-frame past, 4 s at 30 fps)."""
    layers, c_in = [], CHANNELS
    for dil in (1, 2, 4, 8):
        if causal:
            layers += [nn.ConstantPad1d((8 * dil, 0), 0.0), nn.Conv1d(c_in, channels, 9, dilation=dil), nn.ReLU()]
        else:
            layers += [nn.Conv1d(c_in, channels, 9, padding=4 * dil, dilation=dil), nn.ReLU()]
        c_in = channels
    layers.append(nn.Conv1d(channels, n_classes, 1))
    return nn.Sequential(*layers)


STATE_FORMAT = "nodgaze.nod.temporal/1"


def _module(net, lr, weights):
    class TemporalNodModule(L.LightningModule):
        def __init__(self):
            super().__init__()
            self.net = net
            self.register_buffer("w", torch.as_tensor(weights, dtype=torch.float32))

        def training_step(self, batch, _):
            x, y = batch
            loss = torch.nn.functional.cross_entropy(self.net(x), y, weight=self.w, ignore_index=-1)
            self.log("train/loss", loss, prog_bar=False)
            return loss

        def configure_optimizers(self):
            return torch.optim.Adam(self.parameters(), lr=lr)

    return TemporalNodModule()


# the parameters it shares with the SVM detector take their defaults from it (one place per value)
_SVM = {k: p.default for k, p in inspect.signature(NodDetector).parameters.items()}


class TemporalNodDetector:
    """1-D CNN nod / shake detector (module docstring)."""

    def __init__(self, m: int = _SVM["m"], max_gap: int = _SVM["max_gap"], fps: float = _SVM["fps"], channels: int = 32,
                 epochs: int = 15, crop: int = 256, batch_size: int = 16, lr: float = 3e-3,
                 transition: int = _SVM["transition"], augment: bool = False, smooth: int = _SVM["smooth"],
                 threshold_on: float = _SVM["threshold_on"], threshold_off: float = _SVM["threshold_off"],
                 min_len: int = _SVM["min_len"], classes: tuple = ("nod", "shake"),
                 random_state: int = _SVM["random_state"], positives: str = _SVM["positives"],
                 causal: bool = _SVM["causal"]):
        self.m, self.max_gap, self.fps, self.channels, self.epochs = m, max_gap, fps, channels, epochs
        self.crop, self.batch_size, self.lr, self.transition, self.augment = crop, batch_size, lr, transition, augment
        self.smooth, self.threshold_on, self.threshold_off, self.min_len = smooth, threshold_on, threshold_off, min_len
        self.classes, self.random_state = tuple(classes), random_state
        self.positives = positives  # "obvious" (the SVMs' §4.5.6 default) or "all" (subtle gestures too)
        self.causal = bool(causal)  # the online twin: causal convolutions and the causal decoder

    @property
    def features(self) -> str:
        """What the detector reads (the name model files, benchmarks and metrics report)."""
        return "relrot_signals"

    @property
    def kernel(self) -> str:
        return "temporal_cnn_causal" if self.causal else "temporal_cnn"

    def get_params(self) -> dict:
        return {k: getattr(self, k) for k in _PARAMS}

    def context_frames(self) -> tuple[int, int]:
        """``(past, future)``: the frames at the model rate that one frame's margin depends on — the
        network's receptive field (kernel 9, dilations 1, 2, 4, 8: 60 frames each side; causal: 120 past),
        the relative transform's gap ``m`` and a bridged gap (``max_gap`` + 1) on each side
        (:class:`nodgaze.nod.streaming.StreamingLabels`)."""
        field = 4 * (1 + 2 + 4 + 8)
        past, future = (2 * field, 0) if self.causal else (field, field)
        return past + self.m + self.max_gap + 1, future + self.max_gap + 1

    # -- a model file without pickle (nodgaze.nod.model_io) -----------------------------------
    def to_state(self) -> dict:
        """Plain types only (numbers, strings, lists, NumPy arrays): what a skops model file stores."""
        p = self.get_params()
        p["classes"] = list(p["classes"])
        return {"format": STATE_FORMAT, "params": p, "norm": np.asarray(self.norm_, dtype=np.float32),
                "weights": {k: v.detach().cpu().numpy().copy() for k, v in self.net_.state_dict().items()}}

    @classmethod
    def from_state(cls, state: dict) -> "TemporalNodDetector":
        """The detector of :meth:`to_state` (``ValueError`` on a state that is not one)."""
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError(f"not a temporal-CNN state (expected format {STATE_FORMAT!r})")
        p = dict(state["params"])
        unknown = sorted(set(p) - set(_PARAMS))
        if unknown:
            raise ValueError(f"unknown temporal-CNN parameters {unknown}")
        p["classes"] = tuple(p["classes"])
        det = cls(**p)
        net = build_net(det.channels, 1 + len(det.classes), det.causal)
        weights = {k: torch.as_tensor(np.asarray(v)) for k, v in dict(state["weights"]).items()}
        net.load_state_dict(weights, strict=True)  # a missing / extra / misshapen tensor raises
        det.net_ = net.eval()
        det.norm_ = np.asarray(state["norm"], dtype=np.float32).reshape(CHANNELS)
        det.classes_ = np.array(["none", *det.classes])
        return det

    # -- signals --------------------------------------------------------------------------------
    def bank(self, seq, grid_origin: float | None = None) -> TemporalBank:
        """The signals at the model rate (``grid_origin``: the first time of the recording that ``seq`` is a
        stretch of, :func:`nodgaze.nod.features.resample_grid`)."""
        rate = sequence_fps(seq.time_s, self.fps) if len(seq.time_s) > 1 else self.fps
        if abs(rate / self.fps - 1.0) <= 0.05:
            X, ok = relrot_signals(seq.R, seq.t, seq.tracked, self.m, self.max_gap)
            return TemporalBank(X, ok, np.arange(len(X)), 1.0)
        R2, t2, tr2, new_t = resample_pose(seq.R, seq.t, seq.tracked, seq.time_s, self.fps, grid_origin)
        X, ok = relrot_signals(R2, t2, tr2, self.m, self.max_gap)
        idx = np.clip(np.searchsorted(new_t, seq.time_s - 0.5 / self.fps), 0, len(new_t) - 1)
        return TemporalBank(X, ok, idx, rate / self.fps)

    def _targets(self, seq, gestures, b: TemporalBank) -> np.ndarray:
        """Per model-rate frame: class index, or -1 (ignored: invalid, transition, subtle, other labels)."""
        n = len(seq)
        f0 = int(seq.frame[0])
        y, obvious, annotated = frame_labels(f0, n, gestures, self.classes)
        ok = training_mask(f0, n, gestures, self.transition)
        pos = (y > 0) & (obvious if self.positives == "obvious" else True)
        yy = np.where(ok & (pos | ~annotated), y, -1)
        out = np.full(len(b.X), -1, dtype=np.int64)
        out[b.index] = yy  # model-rate frames take the label of the original frame mapped onto them
        out[~b.valid] = -1
        return out

    # -- training -------------------------------------------------------------------------------
    def fit(self, sequences, gestures, banks=None):
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # a tiny network: threads cost more than they give (and the machine is shared)
        try:
            return self._fit(sequences, gestures)
        finally:
            torch.set_num_threads(threads)  # do not leave the caller's torch (e.g. a CLGM) at one thread

    def _fit(self, sequences, gestures):
        torch.manual_seed(self.random_state)
        rng = np.random.default_rng(self.random_state)
        banks = [self.bank(s) for s in sequences]
        ys = [self._targets(s, g, b) for s, g, b in zip(sequences, gestures, banks)]
        counts = np.bincount(np.concatenate([y[y >= 0] for y in ys]), minlength=1 + len(self.classes))
        if (counts[1:] == 0).all():
            raise ValueError("training data holds no obvious gesture of the requested classes")
        weights = counts.sum() / np.maximum(counts, 1) / len(counts)
        weights[counts == 0] = 0.0
        self.norm_ = np.std(np.concatenate([b.X[b.valid] for b in banks]), axis=0).astype(np.float32) + 1e-6
        n_crops = max(8, int(4 * sum(len(b.X) for b in banks) / self.crop))  # each frame in ~4 crops per epoch
        X_all, Y_all = [], []
        for _ in range(n_crops):
            i = int(rng.integers(len(banks)))
            b, y = banks[i], ys[i]
            L_ = min(self.crop, len(b.X))
            s0 = int(rng.integers(0, len(b.X) - L_ + 1))
            x = b.X[s0:s0 + L_] / self.norm_
            if self.augment:
                x = x.copy()
                x[:, :3] *= rng.uniform(0.6, 1.6)
            pad = self.crop - L_
            X_all.append(np.pad(x, ((0, pad), (0, 0))).T)
            Y_all.append(np.pad(y[s0:s0 + L_], (0, pad), constant_values=-1))
        ds = torch.utils.data.TensorDataset(torch.as_tensor(np.stack(X_all)), torch.as_tensor(np.stack(Y_all)))
        dl = torch.utils.data.DataLoader(ds, batch_size=self.batch_size, shuffle=True)
        net = build_net(self.channels, 1 + len(self.classes), self.causal)
        module = _module(net, self.lr, weights)
        trainer = L.Trainer(max_epochs=self.epochs, accelerator="cpu", devices=1, logger=False,
                            enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False)
        trainer.fit(module, dl)
        self.net_ = net.eval()
        self.classes_ = np.array(["none", *self.classes])
        return self

    # -- prediction -----------------------------------------------------------------------------
    def logits(self, seq, bank: TemporalBank | None = None) -> np.ndarray:
        """Per original frame ``(N, 1 + n_classes)`` logits; NaN where the signals are not valid."""
        b = bank if bank is not None else self.bank(seq)
        with torch.no_grad():
            z = self.net_(torch.as_tensor((b.X / self.norm_).T[None]))[0].numpy().T.astype(np.float64)
        z[~b.valid] = np.nan
        return z[b.index]

    def decoder(self) -> Decoder:
        return Decoder(self.smooth, self.threshold_on, self.threshold_off, self.min_len, self.causal)

    def margins(self, seq, bank: TemporalBank | None = None) -> np.ndarray:
        z = self.logits(seq, bank)
        out = np.empty((len(z), z.shape[1] - 1))
        for c in range(1, z.shape[1]):
            out[:, c - 1] = z[:, c] - np.delete(z, c, axis=1).max(axis=1)
        return out

    def predict(self, seq, bank: TemporalBank | None = None) -> np.ndarray:
        b = bank if bank is not None else self.bank(seq)
        return self.decoder().decode(self.margins(seq, b), b.rate_ratio)

    def detect(self, seq, bank: TemporalBank | None = None) -> list[Gesture]:
        lab = self.predict(seq, bank)
        f0 = int(seq.frame[0])
        out = [Gesture(f0 + int(s), f0 + int(e), self.classes[c - 1], "obvious")
               for c in np.unique(lab[lab > 0]) for s, e in mask_to_intervals(lab == c)]
        return sorted(out, key=lambda g: g.start_frame)


_PARAMS = tuple(inspect.signature(TemporalNodDetector.__init__).parameters)[1:]  # the constructor's, stored in files
