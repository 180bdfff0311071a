"""Person-specific adaptation of a generic gaze estimator from n reference samples (thesis §6.5, §6.6.3).

One interface, :class:`Adapter`: ``fit(references: GazeSamples) -> self``, ``predict(samples) -> (N, 2)``
gaze pitch/yaw in radians. Every method starts from the same generic estimator (a
:class:`~nodgaze.gaze.gazenet.GazeNet`) and never changes it:

- :class:`LinAdap` — a linear map on the estimator's output (Liu et al. 2018), scikit-learn;
- :class:`SVRAdap` — SVR on the estimator's second-to-last features (Liu et al. 2018; Krafka et al.
  2016), scikit-learn;
- :class:`FTAdap` — fine-tune a copy of the estimator for 10 epochs of full-batch gradient descent on
  the references;
- :class:`DiffNetAdap` — the differential estimator (Liu et al. 2018; VGG features as in §6.6.3): the
  gaze of a new image is the mean over references of ``g_ref + D(I, I_ref)``;
- :class:`RedFTAdap` — the thesis's method: redirect every reference ``t`` times (Δg from a
  :class:`~nodgaze.redirection.angles.DeltaGazeRange`, label ``g + Δg``), fine-tune 5 epochs on the
  originals + ``t * n`` redirected samples, then 5 on the originals only.

Fine-tuning runs the network in eval mode (batch normalisation with its trained statistics, no
dropout): with n = 1 a batch statistic does not exist, and the thesis's full-batch GD is the same step
for every n this way.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from torch import nn

from nodgaze.core.errors import ConfigError
from nodgaze.core.samples import GazeSamples
from nodgaze.core.tensors import as_tensors


@torch.no_grad()
def predict_net(net: nn.Module, images: torch.Tensor, head: torch.Tensor, batch: int = 512) -> np.ndarray:
    was = net.training
    net.eval()
    out = torch.cat([net(images[i:i + batch], head[i:i + batch]) for i in range(0, len(images), batch)])
    net.train(was)
    return out.numpy()


class Adapter:
    """The estimator-like interface of every adaptation method."""

    name = "adapter"
    min_references = 1

    def fit(self, references: GazeSamples) -> "Adapter":
        raise NotImplementedError

    def predict(self, samples: GazeSamples) -> np.ndarray:
        raise NotImplementedError


class CrossSubject(Adapter):
    """The generic estimator unchanged (the cross-subject column of Tab. 6.1/6.2)."""

    name = "cross_subject"

    def __init__(self, estimator: nn.Module):
        self.estimator = estimator

    def fit(self, references: GazeSamples) -> "CrossSubject":
        return self

    def predict(self, samples: GazeSamples) -> np.ndarray:
        img, head, _ = as_tensors(samples)
        return predict_net(self.estimator, img, head)


class LinAdap(Adapter):
    """Linear map ``g = A g_hat + b`` on the estimator's output, least squares (scikit-learn)."""

    name = "linadap"
    min_references = 2

    def __init__(self, estimator: nn.Module, ridge: float = 1e-4):
        self.estimator, self.ridge = estimator, float(ridge)

    def fit(self, references: GazeSamples) -> "LinAdap":
        # in function: scikit-learn adds 0.3-0.6 s to start-up (python -X importtime)
        from sklearn.linear_model import Ridge

        img, head, gaze = as_tensors(references)
        self.model = Ridge(alpha=self.ridge).fit(predict_net(self.estimator, img, head), gaze.numpy())
        return self

    def predict(self, samples: GazeSamples) -> np.ndarray:
        img, head, _ = as_tensors(samples)
        return self.model.predict(predict_net(self.estimator, img, head)).astype(np.float32)


class SVRAdap(Adapter):
    """RBF SVR per angle on the estimator's second-to-last features (standardised), scikit-learn.

    ``gamma_factor`` multiplies scikit-learn's ``gamma="scale"`` (``1 / (n_features * X.var())`` of the
    standardised features). ``by_n``: ``{n: (C, gamma_factor)}`` chosen per reference count (on validation
    subjects, :func:`nodgaze.adaptation.tasks.select_svr`); a count not in it uses ``C`` / ``gamma_factor``.
    """

    name = "svradap"
    min_references = 2

    def __init__(self, estimator: nn.Module, C: float = 1.0, epsilon: float = 0.01, gamma_factor: float = 1.0,
                 by_n: dict | None = None):
        if float(C) <= 0 or float(gamma_factor) <= 0:
            raise ConfigError("adaptation.svradap", f"C and gamma_factor must be > 0, got {C}, {gamma_factor}")
        self.estimator, self.C, self.epsilon, self.gamma_factor = estimator, float(C), float(epsilon), float(gamma_factor)
        self.by_n = {int(k): (float(v[0]), float(v[1])) for k, v in (by_n or {}).items()}

    @torch.no_grad()
    def _features(self, samples: GazeSamples) -> np.ndarray:
        img, head, _ = as_tensors(samples)
        self.estimator.eval()
        return self.estimator.features(img, head).numpy()

    def fit(self, references: GazeSamples) -> "SVRAdap":
        # in function: scikit-learn adds 0.3-0.6 s to start-up (python -X importtime)
        from sklearn.multioutput import MultiOutputRegressor
        from sklearn.preprocessing import StandardScaler
        from sklearn.svm import SVR

        C, factor = self.by_n.get(len(references), (self.C, self.gamma_factor))
        self.scaler = StandardScaler().fit(self._features(references))
        x = self.scaler.transform(self._features(references))
        var = float(x.var())
        gamma = factor / (x.shape[1] * var) if var > 0 else factor
        self.params = {"C": C, "gamma_factor": factor, "gamma": gamma}
        self.model = MultiOutputRegressor(SVR(kernel="rbf", C=C, epsilon=self.epsilon, gamma=gamma))
        self.model.fit(x, references.gaze)
        return self

    def predict(self, samples: GazeSamples) -> np.ndarray:
        return self.model.predict(self.scaler.transform(self._features(samples))).astype(np.float32)


def fine_tune(net: nn.Module, images: torch.Tensor, head: torch.Tensor, gaze: torch.Tensor, epochs: int,
              optimizer: torch.optim.Optimizer) -> list[float]:
    """``epochs`` full-batch gradient steps of the L1 gaze loss (eq. 5.6's gaze term); eval-mode net."""
    net.eval()
    losses = []
    for _ in range(int(epochs)):
        optimizer.zero_grad()
        loss = (net(images, head) - gaze).abs().sum(1).mean()
        loss.backward()
        optimizer.step()
        losses.append(float(loss.detach()))
    return losses


class FTAdap(Adapter):
    """Fine-tune a copy of the estimator: ``epochs`` (10) full-batch GD steps on the references (§6.6.3);
    ``momentum=0`` is plain gradient descent (the default of ``conf/adaptation``)."""

    name = "ftadap"

    def __init__(self, estimator: nn.Module, epochs: int = 10, lr: float = 0.01, momentum: float = 0.0):
        if int(epochs) < 1:
            raise ConfigError("adaptation.ftadap.epochs", f"must be >= 1, got {epochs}")
        self.estimator, self.epochs, self.lr, self.momentum = estimator, int(epochs), float(lr), float(momentum)

    def _optimizer(self, net: nn.Module) -> torch.optim.Optimizer:
        return torch.optim.SGD(net.parameters(), lr=self.lr, momentum=self.momentum)

    def fit(self, references: GazeSamples) -> "FTAdap":
        self.net = copy.deepcopy(self.estimator)
        img, head, gaze = as_tensors(references)
        self.losses = fine_tune(self.net, img, head, gaze, self.epochs, self._optimizer(self.net))
        return self

    def predict(self, samples: GazeSamples) -> np.ndarray:
        img, head, _ = as_tensors(samples)
        return predict_net(self.net, img, head)


@torch.no_grad()
def redirect_references(redirector: nn.Module, references: GazeSamples, t: int, dg_range,
                        rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``t`` redirected copies of each reference (thesis §6.6.4): images, head (copied), gaze ``g + Δg``."""
    img, head, gaze = as_tensors(references)
    if t <= 0:
        return img[:0], head[:0], gaze[:0]
    img_r, head_r, gaze_r = img.repeat_interleave(t, 0), head.repeat_interleave(t, 0), gaze.repeat_interleave(t, 0)
    dg = torch.from_numpy(dg_range.sample(len(img_r), rng))
    redirector.eval()
    out, _ = redirector.redirect(img_r, dg, head_r)
    return out.clamp(0, 1), head_r, gaze_r + dg


class RedFTAdap(FTAdap):
    """FTAdap with ``t * n`` gaze-redirected samples: 5 epochs originals + redirected, 5 originals (§6.5)."""

    name = "redftadap"

    def __init__(self, estimator: nn.Module, redirector: nn.Module, dg_range, t: int = 10, epochs_mixed: int = 5,
                 epochs_original: int = 5, lr: float = 0.01, momentum: float = 0.0, seed: int = 0):
        super().__init__(estimator, epochs=max(1, int(epochs_mixed) + int(epochs_original)), lr=lr, momentum=momentum)
        if int(t) < 0:
            raise ConfigError("adaptation.t", f"must be >= 0, got {t}")
        self.redirector, self.dg_range, self.t = redirector, dg_range, int(t)
        self.epochs_mixed, self.epochs_original = int(epochs_mixed), int(epochs_original)
        self.rng = np.random.default_rng(seed)

    def fit(self, references: GazeSamples) -> "RedFTAdap":
        self.net = copy.deepcopy(self.estimator)
        img, head, gaze = as_tensors(references)
        img_r, head_r, gaze_r = redirect_references(self.redirector, references, self.t, self.dg_range, self.rng)
        self.redirected = (img_r, head_r, gaze_r)
        opt = self._optimizer(self.net)
        self.losses = fine_tune(self.net, torch.cat([img, img_r]), torch.cat([head, head_r]),
                                torch.cat([gaze, gaze_r]), self.epochs_mixed, opt)
        self.losses += fine_tune(self.net, img, head, gaze, self.epochs_original, opt)
        return self


class DiffNet(nn.Module):
    """Differential gaze network (Liu et al. 2018, VGG features as thesis §6.6.3).

    ``forward(img_a, head_a, img_b, head_b) -> g_a - g_b``: a shared VGG trunk (initialised from the
    generic estimator's), the two features and head poses concatenated, two FC layers.
    """

    def __init__(self, trunk: nn.Module, trunk_features: int, hidden: int = 256, dropout: float = 0.2):
        super().__init__()
        self.trunk = trunk
        self.fc = nn.Sequential(nn.Linear(2 * trunk_features + 4, hidden), nn.ReLU(inplace=True), nn.Dropout(dropout),
                                nn.Linear(hidden, 2))

    @classmethod
    def from_estimator(cls, estimator: nn.Module, hidden: int = 256, dropout: float = 0.2) -> "DiffNet":
        trunk = copy.deepcopy(estimator.trunk)
        return cls(trunk, estimator.trunk.out_features, hidden, dropout)

    def pair(self, fa: torch.Tensor, ha: torch.Tensor, fb: torch.Tensor, hb: torch.Tensor) -> torch.Tensor:
        return self.fc(torch.cat([fa, fb, ha, hb], dim=1))

    def forward(self, img_a, head_a, img_b, head_b) -> torch.Tensor:
        return self.pair(self.trunk(img_a), head_a, self.trunk(img_b), head_b)


class DiffNetAdap(Adapter):
    """The gaze of a new image from n references: mean of ``g_ref + D(I, I_ref)`` (Liu et al. 2018)."""

    name = "diffnet"

    def __init__(self, diffnet: DiffNet):
        self.diffnet = diffnet

    @torch.no_grad()
    def fit(self, references: GazeSamples) -> "DiffNetAdap":
        self.diffnet.eval()
        img, self.ref_head, self.ref_gaze = as_tensors(references)
        self.ref_feat = self.diffnet.trunk(img)
        return self

    @torch.no_grad()
    def predict(self, samples: GazeSamples) -> np.ndarray:
        self.diffnet.eval()
        img, head, _ = as_tensors(samples)
        feat = torch.cat([self.diffnet.trunk(img[i:i + 512]) for i in range(0, len(img), 512)])
        n, k = len(feat), len(self.ref_feat)
        d = self.diffnet.pair(feat.repeat_interleave(k, 0), head.repeat_interleave(k, 0),
                              self.ref_feat.repeat(n, 1), self.ref_head.repeat(n, 1))
        return (self.ref_gaze.repeat(n, 1) + d).reshape(n, k, 2).mean(1).numpy()
