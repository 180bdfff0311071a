"""NAIVE REFERENCE — a straightforward per-frame implementation of the nod features (thesis §4.4).

Not used by the package. It exists to check :func:`nodgaze.nod.features.feature_bank` (same numbers,
tests/nod/test_features.py) and as the "naive" side of the speed ratio in benchmarks/bench_nod.py.
Each frame is handled by itself with Python loops: relative transform (eq. 4.4), Euler angles, the DFT
of each window on its own (``np.fft.rfft`` per window, eq. 4.7), axis by ``np.linalg.eig`` (eq. 4.11) and a
least-squares point (eq. 4.10). Fully tracked sequences only.
"""

from __future__ import annotations

import math

import numpy as np

from nodgaze.geometry import FRONTAL_R, rotation_matrix_to_euler


def _dft_mag_half(x: list[float]) -> list[float]:
    return list(np.abs(np.fft.rfft(np.asarray(x))))


def naive_feature_bank(R, t, m=3, half_window=15, sigma=None, eps=1e-4, d_max=1000.0):
    """Same layout as ``feature_bank(...).X`` for fully tracked input (NaN where the window is incomplete)."""
    R = np.asarray(R, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    n = len(R)
    L = 2 * half_window + 1
    sigma = half_window / 2.0 if sigma is None else sigma
    w = [math.exp(-0.5 * ((k - half_window) / sigma) ** 2) for k in range(L)]
    rel_ang = [None] * n
    cam_diff = [None] * n
    dist = [None] * n
    for k in range(m, n):
        Rr = R[k - m].T @ R[k]
        Tr = R[k - m].T @ (t[k] - t[k - m])
        ypr = rotation_matrix_to_euler(FRONTAL_R @ Rr)
        rel_ang[k] = [ypr[2], ypr[1], ypr[0]]
        e1 = rotation_matrix_to_euler(R[k])
        e0 = rotation_matrix_to_euler(R[k - m])
        cam_diff[k] = [(e1[j] - e0[j] + math.pi) % (2 * math.pi) - math.pi for j in (2, 1, 0)]
        if np.abs(Rr - np.eye(3)).max() <= 1e-12:
            dist[k] = 0.0 if np.linalg.norm(Tr) <= 1e-12 else d_max
        else:
            P = np.linalg.solve(np.eye(3) - Rr + eps * np.eye(3), Tr)
            vals, vecs = np.linalg.eig(Rr)
            u = np.real(vecs[:, np.argmin(np.abs(vals - 1.0))])
            u = u / np.linalg.norm(u)
            nP = np.linalg.norm(P)
            delta = math.acos(max(-1.0, min(1.0, float(P @ u) / nP)))
            dist[k] = min(nP * math.sin(delta), d_max)
    D = 3 * (half_window + 1)
    X = np.full((n, 2 * D + 2), np.nan)
    for c in range(half_window + m, n - half_window):
        row = []
        for j in range(3):
            row += _dft_mag_half([rel_ang[c + o][j] * w[o + half_window] for o in range(-half_window, half_window + 1)])
        ds = [dist[c + o] for o in range(-half_window, half_window + 1)]
        row += [max(ds), sum(ds) / len(ds)]
        for j in range(3):
            row += _dft_mag_half([cam_diff[c + o][j] * w[o + half_window] for o in range(-half_window, half_window + 1)])
        X[c] = row
    return X
