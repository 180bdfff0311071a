"""How much a redirection net actually redirects, measured through a frozen gaze estimator (docs/adaptation.md).

For held-out images ``I`` with head pose ``h`` and requested angles ``dg`` (seeded draws from the run's
``adaptation.dg`` range), the *achieved* redirection is the estimator's gaze change
``a = E(I o R(I, dg, h), h) - E(I, h)``. Reported: the mean ratio of ``a`` projected on ``dg`` to ``|dg|``
(``a . dg / |dg|^2``: 1 = redirects as asked, 0 = redirects nothing, the identity field), the ratio of the
means of the two norms, and the mean angular error ``|a - dg|`` in degrees (pitch/yaw difference).
A net that collapses to the identity scores ratio 0 and error = the mean ``|dg|``.

On the same pairs, where the samples carry gaze labels, the domain adaptation's gaze loss (eq. 6.6)
``|E(I o R(I, dg, h), h) - (g + dg)|`` (radians) is measured too, with its two references: the identity
field's (``E(I, h)`` against ``g + dg``) and the estimator's own error ``|E(I, h) - g|`` (the loss's floor
for a perfect redirector whose output the estimator reads as it reads the input).
"""

from __future__ import annotations

import numpy as np
import torch

from nodgaze.core.tensors import as_tensors

__all__ = ["achieved_redirection"]


@torch.no_grad()
def achieved_redirection(net, estimator, samples, dg_range, num: int = 600, seed: int = 0, batch: int = 256) -> dict:
    """``{"ratio", "norm_ratio", "error_deg", "requested_deg", "num_pairs"}`` on up to ``num`` samples, and
    ``{"gaze_loss", "gaze_loss_identity", "estimator_error"}`` (radians) where every sample has a gaze label."""
    if len(samples) == 0:
        raise ValueError("achieved_redirection needs at least one sample")
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(len(samples), size=min(int(num), len(samples)), replace=False))
    sel = samples.select(idx)
    img, head, gaze = as_tensors(sel)
    dg = torch.from_numpy(dg_range.sample(len(idx), rng))
    was_net, was_est = net.training, estimator.training
    net.eval()
    estimator.eval()
    ach, out, inp = [], [], []
    for i in range(0, len(idx), batch):
        sl = slice(i, i + batch)
        red, _ = net.redirect(img[sl], dg[sl], head[sl])
        out.append(estimator(red, head[sl]))
        inp.append(estimator(img[sl], head[sl]))
        ach.append(out[-1] - inp[-1])
    net.train(was_net)
    estimator.train(was_est)
    a, r = torch.cat(ach).double().numpy(), dg.double().numpy()
    rn2 = np.maximum((r * r).sum(1), 1e-12)
    res = {}
    has = getattr(sel, "has_gaze", None)
    if has is None or np.asarray(has, bool).all():
        g, o, e = gaze.double().numpy(), torch.cat(out).double().numpy(), torch.cat(inp).double().numpy()
        res = {"gaze_loss": float(np.linalg.norm(o - (g + r), axis=1).mean()),
               "gaze_loss_identity": float(np.linalg.norm(e - (g + r), axis=1).mean()),
               "estimator_error": float(np.linalg.norm(e - g, axis=1).mean())}
    return res | {"ratio": float(np.mean((a * r).sum(1) / rn2)),
            "norm_ratio": float(np.linalg.norm(a, axis=1).mean() / np.sqrt(rn2).mean()),
            "error_deg": float(np.degrees(np.linalg.norm(a - r, axis=1)).mean()),
            "requested_deg": float(np.degrees(np.sqrt(rn2)).mean()), "num_pairs": int(len(idx))}
