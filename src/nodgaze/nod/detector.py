"""The nod (and shake) detector as a scikit-learn estimator (thesis §4.4.3, §4.5.3, §4.5.6).

``NodDetector`` computes the per-frame feature bank (:class:`~nodgaze.nod.features.PoseFeatures`),
selects training frames as in §4.5.6 (obvious gestures only by default, 7 transition frames around every onset and
offset dropped, ``neg_ratio`` times more random negatives than positives), and grid-searches a
scikit-learn ``Pipeline([FeatureSelector, StandardScaler (z-normalisation), SVC])`` by 5-fold CV on the
training set (``GroupKFold`` over the training sequences when there are at least ``cv`` of them, so that
frames of one person never sit on both sides of a CV split; ``StratifiedKFold`` otherwise). Prediction is
per frame, then decoded into events (:mod:`nodgaze.nod.decoding`: optional smoothing and hysteresis
of the margins, detections shorter than ``min_len`` (7) frames removed, §4.4.3). Sequences at another
frame rate than ``fps`` are resampled for the features (:meth:`PoseFeatures.bank`).

Beyond the thesis:

- ``classes=("nod", "shake")``: head shake as a second class (multi-class SVC, one-vs-one inside);
- ``gaze=True``: the gaze-stability columns (:func:`nodgaze.nod.features.gaze_stability`; thesis §7.2's
  future work) join the selected feature set; the sequences must carry ``PoseSequence.gaze``;
- ``causal=True``: the online detector — features over the past ``2ΔT + 1`` frames only (half-Gaussian
  on the newest frame) and a causal smoothing that reports a frame as soon as the current positive run has
  lasted ``min_len`` frames, so each decision uses frames ``<= t`` only.
"""

from __future__ import annotations

import inspect

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.model_selection import GridSearchCV, GroupKFold, StratifiedKFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.utils.multiclass import _ovr_decision_function

from nodgaze.nod.augment import Augment, augment_sequences
from nodgaze.posedata.pose_csv import Gesture
from nodgaze.nod.features import FEATURE_SETS, FeatureBank, FeatureSelector, PoseFeatures
from nodgaze.nod.decoding import Decoder, causal_min_length, class_margins
from nodgaze.nod.metrics import mask_to_intervals

__all__ = ["DEFAULT_GRID", "frame_labels", "training_mask", "causal_min_length", "NodDetector", "detect_in_blocks"]

# the feature parameters' defaults are PoseFeatures' (one place per value; docs/ARCHITECTURE.md, "Defaults")
_FEATURE_DEFAULTS = {k: p.default for k, p in inspect.signature(PoseFeatures).parameters.items()}
DEFAULT_GRID = {"linear": {"C": [0.01, 0.1, 1.0]}, "rbf": {"C": [1.0, 10.0], "gamma": [0.005, 0.02]}}


def frame_labels(first_frame: int, n: int, gestures, classes=("nod",)):
    """Per-frame targets from annotations (the gestures CSV intervals of docs/ARCHITECTURE.md, end inclusive).

    Returns ``(y (N,) int, obvious (N,) bool, annotated (N,) bool)``: ``y`` is ``1 + classes.index(label)``
    inside a gesture of a listed class and 0 elsewhere; ``obvious`` marks frames of obvious gestures of a
    listed class; ``annotated`` any gesture of any label (the transition zones: :func:`training_mask`).
    """
    y = np.zeros(n, dtype=np.int64)
    obvious = np.zeros(n, dtype=bool)
    annotated = np.zeros(n, dtype=bool)
    for g in gestures:
        s, e = max(g.start_frame - first_frame, 0), min(g.end_frame - first_frame, n - 1)
        if e < s:
            continue
        annotated[s:e + 1] = True
        if g.label in classes:
            y[s:e + 1] = 1 + classes.index(g.label)
            if g.strength == "obvious":
                obvious[s:e + 1] = True
    return y, obvious, annotated


def training_mask(first_frame: int, n: int, gestures, transition: int = 7) -> np.ndarray:
    """Frames usable for training (§4.5.6): not within ``transition`` frames of any onset or offset."""
    bad = np.zeros(n, dtype=bool)
    for g in gestures:
        for b in (g.start_frame - first_frame, g.end_frame - first_frame):
            bad[max(b - transition, 0):max(min(b + transition + 1, n), 0)] = True
    return ~bad


class NodDetector(BaseEstimator, ClassifierMixin):
    """Head-nod (and shake) detector from pose sequences (thesis §4.4.3, §4.5.6).

    ``fit(sequences, gestures)``: lists of :class:`~nodgaze.posedata.pose_csv.PoseSequence` and of gesture
    lists. ``predict(sequence)``: per-frame labels (0 none, 1 nod, 2 shake) after smoothing.
    Learned: ``classifier_`` (fitted Pipeline), ``best_params_``, ``cv_score_``, ``classes_``.
    """

    def __init__(self, features: str = "relrot_axisdist", kernel: str = "rbf", m: int = _FEATURE_DEFAULTS["m"],
                 half_window: int = _FEATURE_DEFAULTS["half_window"], sigma: float | None = _FEATURE_DEFAULTS["sigma"],
                 eps: float = _FEATURE_DEFAULTS["eps"], d_max: float = _FEATURE_DEFAULTS["d_max"],
                 max_gap: int = _FEATURE_DEFAULTS["max_gap"], causal: bool = _FEATURE_DEFAULTS["causal"],
                 classes: tuple = ("nod",), grid: dict | None = None, cv: int = 5,
                 neg_ratio: float = 3.2, transition: int = 7, min_len: int = 7, max_pos: int = 2000,
                 random_state: int = 0, n_jobs: int = 1, smooth: int = 1, threshold_on: float = 0.0,
                 threshold_off: float = 0.0,
                 fps: float = _FEATURE_DEFAULTS["fps"], positives: str = "obvious", augment: dict | None = None, gaze: bool = False):
        self.features = features
        self.gaze = gaze
        self.kernel = kernel
        self.m = m
        self.half_window = half_window
        self.sigma = sigma
        self.eps = eps
        self.d_max = d_max
        self.max_gap = max_gap
        self.causal = causal
        self.classes = classes
        self.grid = grid
        self.cv = cv
        self.neg_ratio = neg_ratio
        self.transition = transition
        self.min_len = min_len
        self.max_pos = max_pos
        self.random_state = random_state
        self.n_jobs = n_jobs
        self.smooth = smooth
        self.threshold_on = threshold_on
        self.threshold_off = threshold_off
        self.fps = fps
        self.positives = positives
        self.augment = augment

    # -- features -------------------------------------------------------------------------------
    def featurizer(self) -> PoseFeatures:
        return PoseFeatures(self.m, self.half_window, self.sigma, self.eps, self.d_max, self.max_gap, self.causal,
                            self.fps, bool(getattr(self, "gaze", False)))

    def bank(self, seq, grid_origin: float | None = None) -> FeatureBank:
        return self.featurizer().bank(seq, grid_origin)

    def context_frames(self) -> tuple[int, int]:
        """``(past, future)``: the frames at the model rate that one frame's margin depends on — the
        feature window (``ΔT`` each side; causal: ``2ΔT`` past), the gap ``m`` and a bridged gap
        (``max_gap`` + 1) on each side (:class:`nodgaze.nod.streaming.StreamingLabels`)."""
        past, future = (2 * self.half_window, 0) if self.causal else (self.half_window, self.half_window)
        return past + self.m + self.max_gap + 1, future + self.max_gap + 1

    # -- training -------------------------------------------------------------------------------
    def training_samples(self, banks, sequences, gestures, seq_groups=None):
        """``(X, y, groups)`` of the frames selected for training (§4.5.6; ``positives="all"`` also takes
        the subtle gestures as positives). ``seq_groups``: the CV group of each sequence (default: its index;
        an augmented copy shares its original's group)."""
        rng = np.random.default_rng(self.random_state)
        classes = tuple(self.classes)
        pos_X, pos_y, pos_g, neg_X, neg_g = [], [], [], [], []
        for i, (b, seq, ges) in enumerate(zip(banks, sequences, gestures)):
            n = len(b.X)
            y, obvious, annotated = frame_labels(int(seq.frame[0]), n, ges, classes)
            ok = b.valid & training_mask(int(seq.frame[0]), n, ges, self.transition)
            pos = ok & (y > 0) & (obvious if self.positives == "obvious" else True)
            neg = ok & ~annotated
            gi = i if seq_groups is None else seq_groups[i]
            pos_X.append(b.X[pos])
            pos_y.append(y[pos])
            pos_g.append(np.full(pos.sum(), gi))
            neg_X.append(b.X[neg])
            neg_g.append(np.full(neg.sum(), gi))
        Xp, yp, gp = np.concatenate(pos_X), np.concatenate(pos_y), np.concatenate(pos_g)
        Xn, gn = np.concatenate(neg_X), np.concatenate(neg_g)
        if len(Xp) > self.max_pos:
            k = rng.choice(len(Xp), self.max_pos, replace=False)
            Xp, yp, gp = Xp[k], yp[k], gp[k]
        n_neg = min(len(Xn), int(round(self.neg_ratio * max(len(Xp), 1))))
        k = rng.choice(len(Xn), n_neg, replace=False)
        X = np.concatenate([Xp, Xn[k]])
        y = np.concatenate([yp, np.zeros(n_neg, dtype=np.int64)])
        return X, y, np.concatenate([gp, gn[k]])

    def _search(self, X, y, groups) -> GridSearchCV:
        if self.features not in FEATURE_SETS:
            raise ValueError(f"features must be one of {FEATURE_SETS}, got {self.features!r}")
        if self.kernel not in ("linear", "rbf"):
            raise ValueError(f"kernel must be 'linear' or 'rbf', got {self.kernel!r}")
        grid = (self.grid or DEFAULT_GRID)[self.kernel]
        pipe = Pipeline([("select", FeatureSelector(self.features, self.half_window, bool(self.gaze))),
                         ("scale", StandardScaler()),
                         ("svc", SVC(kernel=self.kernel, cache_size=500))])
        param_grid = {f"svc__{k}": list(v) for k, v in grid.items() if self.kernel == "rbf" or k != "gamma"}
        n_groups = len(np.unique(groups))
        min_class = np.bincount(y).min() if len(np.unique(y)) > 1 else 0
        if n_groups >= self.cv:
            splitter = GroupKFold(n_splits=self.cv)
        else:
            splitter = StratifiedKFold(n_splits=max(2, min(self.cv, min_class)), shuffle=True,
                                       random_state=self.random_state)
        scoring = "f1" if len(np.unique(y)) == 2 else "f1_macro"
        gs = GridSearchCV(pipe, param_grid, scoring=scoring, cv=splitter, n_jobs=self.n_jobs, refit=True)
        gs.fit(X, y, **({"groups": groups} if isinstance(splitter, GroupKFold) else {}))
        return gs

    def fit(self, sequences, gestures, banks=None):
        """Fit on pose sequences and their gesture lists; ``banks`` (precomputed :meth:`bank` outputs)
        skips the feature computation."""
        banks = banks if banks is not None else [self.bank(s) for s in sequences]
        seq_groups = list(range(len(sequences)))
        if self.positives not in ("obvious", "all"):
            raise ValueError(f"positives must be 'obvious' or 'all', got {self.positives!r}")
        if self.augment and int(dict(self.augment).get("copies", 0)) > 0:
            aug_s, aug_g = augment_sequences(sequences, gestures, Augment(**dict(self.augment)),
                                             np.random.default_rng(self.random_state + 7))
            sequences, gestures = list(sequences) + aug_s, list(gestures) + aug_g
            banks = list(banks) + [self.bank(s) for s in aug_s]
            seq_groups = seq_groups * (1 + int(dict(self.augment)["copies"]))
        X, y, groups = self.training_samples(banks, sequences, gestures, seq_groups)
        if len(np.unique(y)) < 2:
            raise ValueError("training data holds no obvious gesture of the requested classes")
        gs = self._search(X, y, groups)
        self.classifier_ = gs.best_estimator_
        self.best_params_ = {k.removeprefix("svc__"): v for k, v in gs.best_params_.items()}
        self.cv_score_ = float(gs.best_score_)
        present = np.unique(y)
        self.classes_ = np.array(["none"] + [self.classes[c - 1] for c in present[1:]])
        self.n_train_ = {"pos": int((y > 0).sum()), "neg": int((y == 0).sum())}
        return self

    # -- prediction -----------------------------------------------------------------------------
    def decision_function(self, seq, bank: FeatureBank | None = None) -> np.ndarray:
        """SVM decision values per frame: ``(N,)`` for a binary detector, ``(N, n_classes)`` otherwise;
        NaN on frames without features."""
        b = bank if bank is not None else self.bank(seq)
        svc = self.classifier_[-1]
        n_cls = len(svc.classes_)
        out = np.full((len(b.X),) if n_cls == 2 else (len(b.X), n_cls), np.nan)
        if b.valid.any():
            out[b.valid] = self._decision(b.X[b.valid])
        return out

    def _decision(self, X: np.ndarray) -> np.ndarray:
        """The pipeline's decision values; for a linear kernel from the SVC's primal weights (``coef_``:
        one dot product per pairwise classifier instead of one per support vector, the same values to
        rounding; the one-vs-one votes are turned into one-vs-rest scores as scikit-learn does)."""
        svc = self.classifier_[-1]
        if svc.kernel != "linear":
            return self.classifier_.decision_function(X)

        Z = self.classifier_[:-1].transform(X)
        ovo = Z @ svc.coef_.T + svc.intercept_
        if len(svc.classes_) == 2:
            return ovo.ravel()
        return _ovr_decision_function(ovo < 0, -ovo, len(svc.classes_))

    def predict_raw(self, seq, bank: FeatureBank | None = None) -> np.ndarray:
        """Per-frame labels before smoothing (0 on frames without features)."""
        b = bank if bank is not None else self.bank(seq)
        out = np.zeros(len(b.X), dtype=np.int64)
        if b.valid.any():
            out[b.valid] = self.classifier_.predict(b.X[b.valid])
        return out

    def decoder(self) -> Decoder:
        """The event decoder (smoothing, hysteresis, minimum length; :mod:`nodgaze.nod.decoding`)."""
        return Decoder(self.smooth, self.threshold_on, self.threshold_off, self.min_len, self.causal)

    def margins(self, seq, bank: FeatureBank | None = None) -> np.ndarray:
        """Per-frame margins ``(N, n_gesture_classes)`` of the gesture classes (column k: SVC class k + 1)."""
        return class_margins(self.decision_function(seq, bank))

    def predict(self, seq, bank: FeatureBank | None = None) -> np.ndarray:
        """Per-frame labels (0 none, 1 nod, 2 shake) after event decoding (:meth:`decoder`)."""
        b = bank if bank is not None else self.bank(seq)
        return self.decoder().decode(self.margins(seq, b), b.rate_ratio)

    def detect(self, seq, bank: FeatureBank | None = None) -> list[Gesture]:
        """Detected events as :class:`Gesture` (frame numbers of ``seq``). ``strength`` is "obvious" when
        the event's mean decision value is beyond the margin (>= 1), "subtle" otherwise."""
        b = bank if bank is not None else self.bank(seq)
        lab = self.predict(seq, b)
        dec = self.decision_function(seq, b)
        names = list(self.classes_)
        svc_classes = list(self.classifier_[-1].classes_)
        out = []
        for c in np.unique(lab[lab > 0]):
            for s, e in mask_to_intervals(lab == c):
                if dec.ndim == 1:
                    score = float(np.nanmean(dec[s:e + 1]))
                else:
                    # ovr votes + confidence: won every pairwise vote on average -> beyond the margin
                    score = float(np.nanmean(dec[s:e + 1, svc_classes.index(c)])) - (len(svc_classes) - 2)
                f0 = int(seq.frame[0])
                out.append(Gesture(f0 + int(s), f0 + int(e), names[svc_classes.index(c)],
                                   "obvious" if score >= 1.0 else "subtle"))
        return sorted(out, key=lambda g: g.start_frame)


def detect_in_blocks(det, seq, block_s: float = 600.0, margin_s: float = 30.0) -> list[Gesture]:
    """``det.detect(seq)`` on blocks of ``block_s`` seconds with ``margin_s`` of context on each side, so
    the features of a long recording never exist all at once (memory bounded by the block, not the
    recording). An event is kept from the block whose core holds its first frame; with a margin longer than
    the detector's window, its smoothing and any event, the events are those of one call on the whole
    sequence (tested). Any detector with ``detect(PoseSequence)`` (the SVM one, the temporal CNN)."""
    n = len(seq)
    fps = float(seq.fps)
    block, margin = max(int(round(block_s * fps)), 1), int(round(margin_s * fps))
    if n <= block + 2 * margin:
        return list(det.detect(seq))
    f0 = int(seq.frame[0])
    origin = float(seq.time_s[0])  # a recording not at the model rate: every block on the recording's grid
    out = []
    for a in range(0, n, block):
        b = min(a + block, n)
        lo, hi = max(a - margin, 0), min(b + margin, n)
        part = seq.select(slice(lo, hi))
        for g in det.detect(part, det.bank(part, origin)):
            if a <= g.start_frame - f0 < b:
                out.append(g)
    return sorted(out, key=lambda g: g.start_frame)
