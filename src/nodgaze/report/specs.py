"""The tables of docs/RESULTS.md, each declared once: its multiruns (experiments by config name, overrides,
seeds; ``quick`` = CI sizes, ``full`` = the documented sizes), its rows and metric keys, and its findings as
machine-checked claims (:class:`nodgaze.report.results.Claim`). ``python -m nodgaze.report results`` runs,
aggregates and renders them (:mod:`nodgaze.report.results`).

A metric key that the runs do not write (yet) renders as "—" and is listed as missing; a claim on it reads
"no data". Adding a table: a :class:`Table` here and a pair of markers in docs/RESULTS.md.
"""

from __future__ import annotations

from nodgaze.report.results import Block, Claim, Col, Row, Table

SEEDS = [0, 1, 2]

# --------------------------------------------------------------------------------------------- chapter 5
_CH5_MODELS = [("CrtCLGM + MTL", "crtclgm_synthetic"), ("CLGM + MTL", "clgm_synthetic"), ("MTL", "mtl_synthetic"),
               ("Baseline", "baseline_synthetic"), ("MPIIGaze net", "mpiigaze_synthetic")]

CH5_MODELS = Table(
    name="ch5_models",
    title="Fig. 5.6-style comparison on the real-like subjects (§5.7.3, §5.8): test angular error (degrees)",
    blocks=[Block("models", "train.py", {"experiment": [e for _, e in _CH5_MODELS], "seed": SEEDS},
                  fixed=["callbacks.rich_progress_bar=null", "logger=csv"],
                  quick=["data.source.samples_per_subject=60", "data.synthetic.samples_per_subject=600",
                         "clgm.num_samples=600", "trainer.max_epochs=2", "pretrain.epochs=1"],
                  quick_sweep={"experiment": [e for _, e in _CH5_MODELS[:4]]})],
    rows=[Row(label, "models", {"experiment": exp}) for label, exp in _CH5_MODELS],
    cols=[Col("test/angular_error_deg", "test error (°)", per_seed=True),
          Col("pretrain/test_angular_error_deg", "synthetic-only model (°)"),
          Col("test/iris_error_px", "iris centre error (px)", not_for=("Baseline", "MPIIGaze net")),
          Col("test/landmark_error_px", "landmark error (px)", not_for=("Baseline", "MPIIGaze net"))],
    claims=[Claim("CrtCLGM + MTL better than CLGM + MTL (the correction; same pretraining per seed)",
                  ("CrtCLGM + MTL", "test error (°)"), ("CLGM + MTL", "test error (°)"), unit="°"),
            Claim("CrtCLGM + MTL better than MTL", ("CrtCLGM + MTL", "test error (°)"), ("MTL", "test error (°)"),
                  unit="°"),
            Claim("CLGM + MTL better than MTL (the CLGM decoder)", ("CLGM + MTL", "test error (°)"),
                  ("MTL", "test error (°)"), unit="°"),
            Claim("MTL better than Baseline (thesis: not distinguishable)", ("MTL", "test error (°)"),
                  ("Baseline", "test error (°)"), unit="°"),
            Claim("Baseline better than the MPIIGaze net (thesis: slightly)", ("Baseline", "test error (°)"),
                  ("MPIIGaze net", "test error (°)"), unit="°")],
    note="Full: 16 real-like subjects x 400 eyes (10 train / 2 val / 4 test), 4,000 synthetic eyes, CLGM from "
         "5,000 renders, 1 pretraining + 2 mixed epochs; quick: 60 eyes per subject, 600 synthetic eyes, "
         "600 CLGM renders, the MPIIGaze net not run (quick numbers are not comparable with full ones).",
    full_minutes="~35 min (15 runs)")

CH5_CORR = Table(
    name="ch5_landmark_corr",
    title="Fig. 5.1: landmark / gaze correlation (§5.3), |Pearson r|",
    blocks=[Block("corr", "evaluate.py", {"experiment": ["landmark_gaze_correlation"], "seed": [0]},
                  quick=["eyes.num_samples=5000"])],
    rows=[Row("frontal renders", "corr")],
    cols=[Col("corr_iris_x_yaw", "iris x / yaw", 3), Col("corr_iris_y_pitch", "iris y / pitch", 3),
          Col("corr_lid_y_pitch_mean", "lid y / pitch (mean of 16)", 3),
          Col("corr_lid_x_yaw_mean", "lid x / yaw (mean of 16)", 3)],
    claims=[Claim("the iris centre follows the yaw (|r| > 0.9)", ("frontal renders", "iris x / yaw"),
                  threshold=0.9, less=False, digits=3),
            Claim("the iris centre follows the pitch (|r| > 0.9)", ("frontal renders", "iris y / pitch"),
                  threshold=0.9, less=False, digits=3),
            Claim("yaw barely moves the lids (|r| < 0.3)", ("frontal renders", "lid x / yaw (mean of 16)"),
                  threshold=0.3, less=True, digits=3)],
    note="Full: 50,000 frontal samples, gaze uniform in ±45° pitch and yaw; quick: 5,000.",
    full_minutes="~0.5 min")

# --------------------------------------------------------------------------------------------- chapter 3
_VARIANTS = ["mean_shape", "3dmm", "fhm", "headfusion", "no_klt", "no_sym", "no_fitting", "no_klt_lap_sym"]
_HF_COLS = [Col("mean_error_deg", "mean error, tracked frames (°)", per_seed=True),
            Col("yaw_error_deg", "yaw"), Col("pitch_error_deg", "pitch"), Col("roll_error_deg", "roll"),
            Col("acc10", "ACC10, tracked (%)", 1, 100.0), Col("acc10_all_frames", "ACC10, all frames (%)", 1, 100.0),
            Col("lost_ratio", "LR (%)", 1, 100.0), Col("occlusion_lost_ratio", "O-LR (%)", 1, 100.0)]


def _hf_claim(text, a, b, col="mean error, tracked frames (°)", unit="°"):
    return Claim(text, (a, col), (b, col), unit=unit)


CH3_VARIANTS = Table(
    name="ch3_variants",
    title="Tab. 3.2/3.3/3.5/3.6-style systems and ablations on the out-of-model synthetic heads (dlib initialisation)",
    blocks=[Block("variants", "evaluate.py", {"experiment": ["headfusion_synthetic"], "headpose.variant": _VARIANTS,
                                              "seed": SEEDS},
                  fixed=["task.video=false"], full=["data.frames=90"],
                  quick=["data.frames=30"],
                  quick_sweep={"headpose.variant": ["mean_shape", "3dmm", "fhm", "headfusion"]})],
    rows=[Row(v, "variants", {"headpose.variant": v}) for v in _VARIANTS],
    cols=_HF_COLS,
    claims=[_hf_claim("online 3DMM better than the mean shape (§3.7.2)", "3dmm", "mean_shape"),
            _hf_claim("HeadFusion better than the online 3DMM", "headfusion", "3dmm"),
            _hf_claim("HeadFusion better than FHM", "headfusion", "fhm"),
            Claim("HeadFusion loses fewer frames than FHM", ("headfusion", "LR (%)"), ("fhm", "LR (%)"), digits=1,
                  unit=" pp"),
            _hf_claim("without fitting (mean shape in HeadFusion) worse", "headfusion", "no_fitting"),
            _hf_claim("without KLT worse", "headfusion", "no_klt"),
            _hf_claim("without symmetry worse", "headfusion", "no_sym"),
            _hf_claim("without KLT, Laplacian and symmetry worse", "headfusion", "no_klt_lap_sym")],
    note="Per seed 4 sequences (`speech`, `profile_back`, `fast`, `speech@biwi01`) at 640x480; full: 90 frames "
         "each, all 8 configurations; quick: 30 frames, 4 configurations (the others show —; at 30 frames the "
         "reconstruction has not converged, so quick errors are far above the full ones). The mean error is "
         "over the tracked frames; ACC10 over all frames counts a lost frame as a miss.",
    full_minutes="~25 min idle (24 runs, ~40 s each, + rendering 3 x 360 frames)")

CH3_IGT = Table(
    name="ch3_igt",
    title="IGT quality (Tab. 3.1) against the annotation noise we choose",
    blocks=[Block("igt", "evaluate.py", {"experiment": ["headfusion_igt"], "task.annotation_noise_px": [0.5, 1.5, 3.0],
                                         "seed": [0]},
                  full=["data.frames=90"], quick=["data.frames=30"])],
    rows=[Row(f"{n} px", "igt", {"task.annotation_noise_px": n}) for n in (0.5, 1.5, 3.0)],
    cols=[Col("igt_mean_error_deg", "mean error (°)"), Col("igt_frames", "frames used", 0),
          Col("igt_rejected", "rejected", 0), Col("igt_below5_ratio", "< 5° (%)", 1, 100.0),
          Col("igt_below10_ratio", "< 10° (%)", 1, 100.0)],
    claims=[Claim("IGT below 5° mean error at the default 1.5 px", ("1.5 px", "mean error (°)"), threshold=5.0,
                  unit="°")],
    note="Every 5th frame of the seed-0 set; annotations = projected ground-truth landmarks + Gaussian noise. "
         "The result follows from the chosen noise, not a finding.",
    full_minutes="~2 min")

# --------------------------------------------------------------------------------------------- chapter 4
_FEATS = ["baseline", "relrot", "relrot_axisdist"]
_NOD_QUICK = ["nod.generator.n_persons=4", "nod.generator.duration_s=60", "nod.shake=false", "nod.online=false",
              "nod.plots=false", "nod.save_model=false"]

CH4_TAB42 = Table(
    name="ch4_tab42",
    title="Tab. 4.2-style, m = 3: event F (overlap 0.1), leave-one-person-out",
    blocks=[Block("features", "evaluate.py", {"experiment": ["nod_synthetic"], "nod.generator.seed": SEEDS},
                  fixed=["nod.plots=false", "nod.save_model=false"],
                  quick=_NOD_QUICK + ["nod.kernels=[linear]"], replicate="nod.generator.seed")],
    rows=[Row(f, "features", vars={"f": f}) for f in _FEATS],
    cols=[Col("{f}_linear_event_f1", "linear", 3, per_seed=True), Col("{f}_rbf_event_f1", "RBF", 3, full_only=True),
          Col("viewpoint_pitch20_{f}_linear_event_f1", "linear, test viewpoint pitched 20°", 3),
          Col("viewpoint_pitch20_{f}_rbf_event_f1", "RBF, test viewpoint pitched 20°", 3, full_only=True)],
    claims=[Claim("RelRot better than Baseline (linear; Tab. 4.2: slightly)", ("relrot", "linear"),
                  ("baseline", "linear"), less=False, digits=3),
            Claim("RelRot-AxisDist better than RelRot (linear)", ("relrot_axisdist", "linear"),
                  ("relrot", "linear"), less=False, digits=3),
            Claim("the camera-frame Baseline loses event F at a 20° pitched test viewpoint (Fig. 4.12)",
                  ("baseline", "linear, test viewpoint pitched 20°"), ("baseline", "linear"), digits=3),
            Claim("RelRot-AxisDist keeps its event F at a 20° pitched test viewpoint (invariant: difference 0)",
                  ("relrot_axisdist", "linear, test viewpoint pitched 20°"), ("relrot_axisdist", "linear"),
                  digits=3)],
    note="Full: 8 persons x 2 min at 30 fps per generator seed, linear and RBF SVMs, shake and online detectors; "
         "quick: 4 persons x 1 min, linear only.",
    full_minutes="~6 min (3 runs)")

CH4_M = Table(
    name="ch4_m_sweep",
    title="Fig. 4.10: RelRot-AxisDist event F against the frame gap m (linear SVM)",
    blocks=[Block("m", "evaluate.py", {"experiment": ["nod_synthetic"], "nod.m": [1, 3, 5, 7],
                                       "nod.generator.seed": SEEDS},
                  fixed=["nod.plots=false", "nod.save_model=false", "nod.shake=false", "nod.online=false",
                         "nod.feature_sets=[relrot_axisdist]", "nod.kernels=[linear]"],
                  quick=_NOD_QUICK, quick_sweep={"nod.m": [1, 3, 7]}, replicate="nod.generator.seed")],
    rows=[Row(f"m = {m}", "m", {"nod.m": m}) for m in (1, 3, 5, 7)],
    cols=[Col("relrot_axisdist_linear_event_f1", "event F", 3, per_seed=True)],
    claims=[Claim("m = 3 better than m = 1 (thesis: m = 3-5 best)", ("m = 3", "event F"), ("m = 1", "event F"),
                  less=False, digits=3),
            Claim("m = 3 better than m = 7", ("m = 3", "event F"), ("m = 7", "event F"), less=False, digits=3)],
    note="Same sizes as the table above; quick: m = 1, 3, 7.",
    full_minutes="~8 min (12 runs)")

CH4_TEST = Table(
    name="ch4_test_mix",
    title="The shipped nod detector on the never-tuned test setting `test_mix`",
    blocks=[Block("test_mix", "evaluate.py", {"experiment": ["nod_test"], "nod.generator.seed": [7001, 7002, 7003]},
                  fixed=["nod.source=synthetic", "nod.generator.setting=test_mix"],
                  full=["nod.generator.n_persons=8"], quick=["nod.generator.n_persons=4"],
                  replicate="nod.generator.seed")],
    rows=[Row("shipped model", "test_mix")],
    cols=[Col("event_f1", "event F", 3, per_seed=True), Col("event_precision", "P", 2),
          Col("event_recall", "R", 2), Col("shake_event_f1", "shake event F", 2),
          Col("online_event_f1", "online event F", 3)],
    claims=[Claim("event F at least 0.75 (the target; thesis Tab. 4.3 RelRot 0.72)", ("shipped model", "event F"),
                  threshold=0.75, less=False, digits=3)],
    note="Three draws of the setting (generator seeds 7001-7003), 8 persons (quick: 4); nothing is trained here.",
    full_minutes="~2 min")

# --------------------------------------------------------------------------------------------- chapter 6
_METHODS = [("Cross Subject", None), ("LinAdap", "linadap"), ("SVRAdap", "svradap"), ("FTAdap", "ftadap"),
            ("DiffNet", "diffnet"), ("RedFTAdap-noDA", "redftadap_noda"), ("RedFTAdap", "redftadap")]
# Quick sizes at which the components are past the trivial level (measured, seed 0, docs/adaptation.md
# "Quick sizes"): GazeNet 6.99° cross-subject against 31.09° of the training-mean predictor; the redirection
# net's achieved ratio 0.39 before DA, 0.57 after. (The earlier 60 eyes x 3 epochs and 2 epochs on 60 groups
# gave 30.8°, the mean predictor's level, and a ratio of 0.000.) The trained components are reused across the
# three tables' jobs of one seed (adaptation.reuse_components): Tab. 6.1, the redirection table and the 6 t
# values of Fig. 6.6 train them once per seed.
_CH6_QUICK = ["data.source.samples_per_subject=100", "trainer.max_epochs=8", "redirection.epochs=8",
              "redirection.optimizer.lr=3e-3", "redirection.data.source.num_groups=150",
              "redirection.data.num_pairs=2000", "redirection.data.val_pairs=128", "redirection.data.val_groups=10",
              "adaptation.rounds=2", "adaptation.diffnet.num_pairs=3000",
              "adaptation.diffnet.val_pairs=200", "adaptation.diffnet.epochs=2", "adaptation.ftadap.select_rounds=1",
              "adaptation.ftadap.lr_select=[0.001,0.0003]", "data.test_subjects=3"]

CH6_TAB61 = Table(
    name="ch6_tab61",
    title="Tab. 6.1/6.2 and 6.5/6.6: adapted errors (degrees, mean over the test subjects)",
    blocks=[Block("adapt", "evaluate.py", {"experiment": ["redftadap_synthetic"], "seed": SEEDS},
                  quick=_CH6_QUICK)],
    rows=[Row(f"n = {n}", "adapt", vars={"n": n}) for n in (1, 5, 9)],
    cols=[Col("mean_predictor_deg", "training-mean predictor", not_for=("n = 1", "n = 5")),
          Col("cross_subject_deg", "Cross Subject")] +
         [Col(f"{m}_n{{n}}_deg", label, not_for=("n = 1",) if m in ("linadap", "svradap") else ())
          for label, m in _METHODS if m],
    claims=[Claim("FTAdap below cross-subject at n = 9 (§6.7.2)", ("n = 9", "ftadap_n9_deg"),
                  ("n = 9", "cross_subject_deg"), unit="°"),
            Claim("FTAdap below cross-subject at n = 1", ("n = 1", "ftadap_n1_deg"), ("n = 1", "cross_subject_deg"),
                  unit="°"),
            Claim("RedFTAdap below FTAdap at n = 9", ("n = 9", "redftadap_n9_deg"), ("n = 9", "ftadap_n9_deg"),
                  unit="°"),
            Claim("RedFTAdap below FTAdap at n = 1", ("n = 1", "redftadap_n1_deg"), ("n = 1", "ftadap_n1_deg"),
                  unit="°"),
            Claim("RedFTAdap below DiffNet at n = 9", ("n = 9", "redftadap_n9_deg"), ("n = 9", "diffnet_n9_deg"),
                  unit="°"),
            Claim("domain adaptation helps: RedFTAdap below RedFTAdap-noDA at n = 9 (Tab. 6.5/6.6)",
                  ("n = 9", "redftadap_n9_deg"), ("n = 9", "redftadap_noda_n9_deg"), unit="°"),
            Claim("LinAdap below cross-subject at n = 9", ("n = 9", "linadap_n9_deg"), ("n = 9", "cross_subject_deg"),
                  unit="°")],
    note="Full: 16 real-like subjects x 200 eyes (8 train / 2 val / 6 test), GazeNet 12 epochs, redirection net 12 "
         "epochs + 4 of domain adaptation (the epoch of the lowest gaze loss on validation pairs kept), 10 reference "
         "draws per subject; quick: 100 eyes per subject, GazeNet 8 epochs, redirection 8 epochs (lr 3e-3) on 150 "
         "groups + 4 of DA, DiffNet 3,000 pairs x 2 epochs, 3 test subjects, 2 draws, FTAdap rate grid 0.001 / 0.0003 extended until interior. Cross Subject is the same "
         "number in every row; the training-mean predictor (the trivial baseline of the estimator) on the same "
         "test subjects is in the n = 9 row.",
    full_minutes="~11 min a seed idle (33 min)")

CH6_REDIRECTION = Table(
    name="ch6_redirection",
    title="§6.5-6.6: does the redirection still redirect after domain adaptation? (held-out pairs, frozen estimator)",
    blocks=[Block("adapt", "evaluate.py", {"experiment": ["redftadap_synthetic"], "seed": SEEDS}, quick=_CH6_QUICK)],
    rows=[Row("before DA", "adapt", vars={"when": "before"}), Row("after DA", "adapt", vars={"when": "after"})],
    cols=[Col("redirection_achieved_ratio_{when}_da", "achieved / requested Δg", digits=3, per_seed=True),
          Col("redirection_achieved_error_deg_{when}_da", "angular error of the achieved Δg (°)"),
          Col("redirection_achieved_requested_deg", "requested Δg (°)"),
          Col("redirection_gaze_loss_{when}_da", "DA gaze loss, eq. 6.6 (rad)", digits=4, per_seed=True),
          Col("redirection_gaze_loss_identity", "identity field's gaze loss (rad)", digits=4),
          Col("redirection_gaze_loss_estimator_floor", "estimator's own error (rad)", digits=4)],
    claims=[Claim("the achieved ratio does not fall with domain adaptation", ("after DA", "achieved / requested Δg"),
                  ("before DA", "achieved / requested Δg"), less=False, digits=3),
            Claim("the DA gaze loss (eq. 6.6, held-out pairs) falls with domain adaptation",
                  ("after DA", "DA gaze loss, eq. 6.6 (rad)"), ("before DA", "DA gaze loss, eq. 6.6 (rad)"),
                  digits=4)],
    note="The same runs' metrics as Tab. 6.1 (same overrides): the frozen gaze estimator's change between input and "
         "redirected image against the requested Δg on held-out pairs, before and after DA, and on the same pairs "
         "the DA gaze loss (eq. 6.6; `da_gaze_loss_start` / `_end` in metrics.json) beside the identity field's "
         "and the estimator's own error (the loss's floor); the DA epoch is chosen on validation-subject pairs. "
         "The runs reuse Tab. 6.1's trained components (same config and seed).",
    full_minutes="the Tab. 6.1 runs (~33 min)")

CH6_T = Table(
    name="ch6_fig66",
    title="Fig. 6.6: RedFTAdap at n = 9 against t, as a multirun over adaptation.t",
    blocks=[Block("t", "evaluate.py", {"experiment": ["redftadap_synthetic"], "adaptation.t": [0, 5, 10, 25, 50, 100],
                                       "seed": SEEDS},
                  fixed=["adaptation.methods=[redftadap]", "adaptation.ns=[9]", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"], quick=_CH6_QUICK)],
    rows=[Row(f"t = {t}", "t", {"adaptation.t": t}) for t in (0, 5, 10, 25, 50, 100)],
    cols=[Col("redftadap_n9_deg", "RedFTAdap n = 9 (°)", per_seed=True), Col("cross_subject_deg", "Cross Subject")],
    claims=[Claim("t = 10 better than t = 0 (redirected samples help)", ("t = 10", "RedFTAdap n = 9 (°)"),
                  ("t = 0", "RedFTAdap n = 9 (°)"), unit="°"),
            Claim("t = 10 better than t = 50 (decline beyond 25)", ("t = 10", "RedFTAdap n = 9 (°)"),
                  ("t = 50", "RedFTAdap n = 9 (°)"), unit="°")],
    note="t = 0, 5, 10, 25, 50, 100 x seeds 0-2 at the sizes above (quick and full); the estimator, redirection "
         "net and DA are trained once per seed and reused by the other jobs (adaptation.reuse_components), only "
         "RedFTAdap's rate selection and the protocol run per t; two jobs at a time (joblib launcher): parallel jobs "
         "of one seed wait for its components and reuse them.",
    full_minutes="18 protocol runs on the Tab. 6.1 components (not measured at full size)")

TABLES: dict[str, Table] = {t.name: t for t in [CH5_CORR, CH5_MODELS, CH3_VARIANTS, CH3_IGT, CH4_TAB42, CH4_M,
                                                 CH4_TEST, CH6_TAB61, CH6_REDIRECTION, CH6_T]}
