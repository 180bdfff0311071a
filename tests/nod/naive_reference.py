"""NAIVE REFERENCE — a straightforward per-window implementation of the nod detector (thesis §4.4, §4.5.6).

Not used by the package. It exists to check :func:`nodgaze.nod.features.feature_bank` and
:meth:`nodgaze.nod.detector.NodDetector.margins` (same numbers: tests/nod/test_features.py,
tests/nod/test_naive_reference.py) and as the "naive" side of the speed ratio in benchmarks/bench_nod.py.

It processes the poses as a stream, one frame at a time, with Python loops and no batching:

- each new frame ``k`` gets its own per-frame quantities once (a streaming implementation keeps them in
  a buffer): relative transform to frame ``k - m`` (eq. 4.4), its Euler angles, the camera-frame Euler
  differences, and the rotation-axis distance with ``np.linalg.eig`` and a least-squares point
  (eq. 4.10-4.11);
- as soon as the window centred on frame ``c = k - ΔT`` is complete, that window's feature row is built
  from the buffer: the Gaussian-windowed DFT of each angle series by its own ``np.fft.rfft`` (eq. 4.7-4.9),
  the axis distance's max and mean, the camera-frame DFTs;
- the row is classified on its own: the feature set's columns, standardised with the fitted scaler, the
  SVM decision computed from the support vectors, dual coefficients and intercepts (one-vs-one, linear
  or RBF kernel) and turned into per-class scores the way scikit-learn's ``decision_function`` does
  (``decision_function_shape="ovr"``).

Fully tracked sequences only (no gap bridging, no resampling).
"""

from __future__ import annotations

import math

import numpy as np

from nodgaze.geometry import FRONTAL_R, rotation_matrix_to_euler


def _dft_mag_half(x: list[float]) -> list[float]:
    return list(np.abs(np.fft.rfft(np.asarray(x))))


def _frame_quantities(R, t, k, m, eps, d_max):
    """Per-frame quantities of frame ``k`` (``k >= m``): relative (roll, pitch, yaw), camera-frame
    differences, axis distance."""
    Rr = R[k - m].T @ R[k]
    Tr = R[k - m].T @ (t[k] - t[k - m])
    ypr = rotation_matrix_to_euler(FRONTAL_R @ Rr)
    rel = [ypr[2], ypr[1], ypr[0]]
    e1 = rotation_matrix_to_euler(R[k])
    e0 = rotation_matrix_to_euler(R[k - m])
    cam = [(e1[j] - e0[j] + math.pi) % (2 * math.pi) - math.pi for j in (2, 1, 0)]
    if np.abs(Rr - np.eye(3)).max() <= 1e-12:
        dist = 0.0 if np.linalg.norm(Tr) <= 1e-12 else d_max
    else:
        P = np.linalg.solve(np.eye(3) - Rr + eps * np.eye(3), Tr)
        vals, vecs = np.linalg.eig(Rr)
        u = np.real(vecs[:, np.argmin(np.abs(vals - 1.0))])
        u = u / np.linalg.norm(u)
        nP = np.linalg.norm(P)
        delta = math.acos(max(-1.0, min(1.0, float(P @ u) / nP)))
        dist = min(nP * math.sin(delta), d_max)
    return rel, cam, dist


def naive_feature_rows(R, t, m=3, half_window=15, sigma=None, eps=1e-4, d_max=1000.0):
    """Yield ``(c, row)``: the feature row of frame ``c`` (layout of ``feature_bank(...).X``) as soon as its
    window is complete, frame by frame."""
    R = np.asarray(R, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    L = 2 * half_window + 1
    sigma = half_window / 2.0 if sigma is None else sigma
    w = [math.exp(-0.5 * ((k - half_window) / sigma) ** 2) for k in range(L)]
    buf: dict[int, tuple] = {}  # per-frame quantities of the frames the open windows still need
    for k in range(m, len(R)):
        buf[k] = _frame_quantities(R, t, k, m, eps, d_max)
        buf.pop(k - L, None)
        c = k - half_window
        if c - half_window < m:
            continue
        win = [buf[c + o] for o in range(-half_window, half_window + 1)]
        row = []
        for j in range(3):
            row += _dft_mag_half([q[0][j] * w[i] for i, q in enumerate(win)])
        ds = [q[2] for q in win]
        row += [max(ds), sum(ds) / len(ds)]
        for j in range(3):
            row += _dft_mag_half([q[1][j] * w[i] for i, q in enumerate(win)])
        yield c, row


def naive_feature_bank(R, t, m=3, half_window=15, sigma=None, eps=1e-4, d_max=1000.0):
    """Same layout as ``feature_bank(...).X`` for fully tracked input (NaN where the window is incomplete)."""
    n = len(R)
    X = np.full((n, 6 * (half_window + 1) + 2), np.nan)
    for c, row in naive_feature_rows(R, t, m, half_window, sigma, eps, d_max):
        X[c] = row
    return X


def naive_svm_scores(pipeline, row) -> list[float]:
    """Per-class scores of one feature row, computed from the fitted pipeline's parameters (module docstring):
    equal to ``pipeline.decision_function(row[None])[0]``."""
    select, scale, svc = pipeline[0], pipeline[1], pipeline[-1]
    x = np.asarray(row, dtype=np.float64)[select.columns_]
    z = (x - scale.mean_) / scale.scale_
    sv = svc.support_vectors_
    if svc.kernel == "linear":
        kv = sv @ z
    elif svc.kernel == "rbf":
        kv = np.exp(-svc._gamma * np.sum((sv - z) ** 2, axis=1))
    else:
        raise ValueError(f"naive reference: unsupported kernel {svc.kernel!r}")
    n_cls = len(svc.classes_)
    starts = np.concatenate([[0], np.cumsum(svc.n_support_)])
    dual = svc._dual_coef_  # libsvm's coefficients (the public dual_coef_ is sign-flipped for 2 classes)
    pair = []
    p = 0
    for i in range(n_cls):
        for j in range(i + 1, n_cls):
            si, sj = slice(starts[i], starts[i + 1]), slice(starts[j], starts[j + 1])
            d = float(dual[j - 1, si] @ kv[si] + dual[i, sj] @ kv[sj] + svc._intercept_[p])
            pair.append(d)
            p += 1
    if n_cls == 2:
        return [-pair[0]]  # scikit-learn's binary decision_function: positive for classes_[1]
    # one-vs-one -> one-vs-rest scores: votes plus confidences squashed into (-1/3, 1/3)
    # (scikit-learn's sklearn.utils.multiclass._ovr_decision_function)
    votes = [0.0] * n_cls
    conf = [0.0] * n_cls
    p = 0
    for i in range(n_cls):
        for j in range(i + 1, n_cls):
            d = pair[p]
            if d >= 0:
                votes[i] += 1
            else:
                votes[j] += 1
            conf[i] += d
            conf[j] -= d
            p += 1
    return [votes[c] + conf[c] / (3.0 * (abs(conf[c]) + 1.0)) for c in range(n_cls)]


def naive_decisions(detector, R, t) -> np.ndarray:
    """The detector's per-frame SVM scores (``NodDetector.decision_function`` layout, NaN where the window
    is incomplete), by the per-window stream above."""
    n = len(R)
    n_cls = len(detector.classifier_[-1].classes_)
    out = np.full((n,) if n_cls == 2 else (n, n_cls), np.nan)
    for c, row in naive_feature_rows(R, t, detector.m, detector.half_window, detector.sigma, detector.eps,
                                     detector.d_max):
        s = naive_svm_scores(detector.classifier_, row)
        out[c] = s[0] if n_cls == 2 else s
    return out


def naive_predict(detector, R, t) -> np.ndarray:
    """Per-frame labels: the per-window scores through the detector's own event decoder."""
    from nodgaze.nod.decoding import class_margins

    return detector.decoder().decode(class_margins(naive_decisions(detector, R, t)))
