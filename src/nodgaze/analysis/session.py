"""``python analyze.py input=<session folder>``: a multi-party session of synchronized recordings -> who
looks at whom, mutual gaze, and the listeners' nods (docs/analysis.md, "Sessions").

A session folder holds ``session.yaml`` (format: ``session.schema.json``, JSON Schema 2020-12, id
``nodgaze.session/1``)::

    participants:                     # two or more
      - name: p1
        recording: p1_rgbd            # an RGB-D folder, a BIWI sequence or a video file, relative to the folder
        camera_to_room: [[...], [...], [...], [0, 0, 0, 1]]   # 4x4, mm: X_room = R X_cam + t
        time_offset_s: 0.0            # session time = recording time + offset
        speech: p1_speech.csv         # optional speech activity: start_s,end_s rows (recording time)
    targets:                          # optional named targets in the room frame
      - {name: cup, position_mm: [0, 40, 0]}
    fps: 15                           # optional: the session's frame rate (default the first recording's)
    truth: truth.csv                  # optional: frame,time_s,person,target rows (session time) -> accuracies
    synthetic: {seed: 0}              # optional: recordings "synthetic:<name>" (and speech, truth
                                      # "synthetic") are generated once by nodgaze.synth.session

:func:`load_session` checks all of it before anything is analysed or generated: the schema, then rigid
extrinsics (orthonormal rotation with det +1, last row 0 0 0 1), unique names, the files it names, the
targets the truth names; a fault is one :class:`~nodgaze.core.errors.DataError` line naming the file and
the field (``session.yaml: participants[1].camera_to_room: ...``).

:func:`analyze_session`: each participant is analysed by :func:`nodgaze.analysis.tasks.analyze_recording`
into ``participants/<name>/`` (the single-recording outputs), in parallel processes (joblib,
``analysis.session.jobs``); one participant that fails entirely is reported and the others go on (frames it
cannot read are already lost frames inside its own analysis). On a cluster, a Hydra multirun over
``analysis.session.only=p1,p2,...`` analyses one participant per job and
``analysis.session.participants_dir=<those runs' participants folder>`` merges them. The merge
(:mod:`nodgaze.analysis.vfoa`) writes ``session.json`` / ``session.csv`` (per frame and person: VFOA
target, angular margin, source gaze | head | none, the head-only VFOA beside it, speaking), mutual-gaze
events, each nod with whom the nodder attended to and who was speaking, ``looks.png`` (who looks at whom,
share of time), ``attention.png`` (a strip per person) and ``session_grid.mp4`` (all views, VFOA drawn).
"""

from __future__ import annotations

import csv
import json
import logging
import os
import logging as _logging
import shutil
import warnings
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

import cv2
from joblib import Parallel, delayed
import numpy as np
import yaml
from omegaconf import OmegaConf
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from nodgaze.analysis.vfoa import angles_to_candidates, decode_vfoa, implied_gaze_from_head, runs
from nodgaze.core.errors import ConfigError, DataError
from nodgaze.core.results import ResultsWriter
from nodgaze.nod.metrics import mask_to_intervals, overlap_fscore
from nodgaze.synth.eyeimages.placement import eyeball_centres_head
from nodgaze.synth.rgbd.conversation import ConversationConfig, _add_eyes
from nodgaze.synth.session import ELSEWHERE, SessionConfig, ensure_session, session_layout

log = logging.getLogger(__name__)

__all__ = ["SESSION_FILE", "SCHEMA_PATH", "Participant", "Session", "is_session", "load_session", "ensure_embedded_session",
           "analyze_session", "merge_session"]

SESSION_FILE = "session.yaml"
SCHEMA_PATH = Path(__file__).with_name("session.schema.json")
SYNTHETIC = "synthetic"


@dataclass
class Participant:
    name: str
    recording: Path
    T_room_cam: np.ndarray
    time_offset_s: float = 0.0
    speech: Path | None = None


@dataclass
class Session:
    path: Path  # session.yaml
    name: str
    participants: list
    targets: dict = field(default_factory=dict)  # name -> (3,) room mm
    fps: float | None = None
    truth: Path | None = None
    synthetic: dict | None = None

    @property
    def names(self) -> list:
        return [p.name for p in self.participants]


def is_session(path) -> bool:
    p = Path(str(path)).expanduser()
    return (p.is_dir() and (p / SESSION_FILE).is_file()) or (p.is_file() and p.name == SESSION_FILE)


def _field(path) -> str:
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out or "(top level)"


def _schema_error(f: Path, doc) -> None:
    # in function: jsonschema adds ~130 ms to start-up (python -X importtime)
    import jsonschema

    schema = json.loads(SCHEMA_PATH.read_text())
    errs = list(jsonschema.Draft202012Validator(schema).iter_errors(doc))
    if not errs:
        return
    e = min(errs, key=lambda e: (len(e.absolute_path), str(e.absolute_path)))
    msg = e.message
    if e.validator in ("minItems", "maxItems") and isinstance(e.instance, list):
        msg = f"has {len(e.instance)} items, {'at least' if e.validator == 'minItems' else 'at most'} {e.validator_value} expected"
    if e.validator == "additionalProperties":
        known = sorted(e.schema.get("properties", {}))
        msg = f"{msg}; known keys: {', '.join(known)}"
    if len(msg) > 200:
        msg = msg[:200] + "..."
    raise DataError(f, f"{_field(e.absolute_path)}: {msg}")


def _check_rigid(f: Path, key: str, M) -> np.ndarray:
    M = np.asarray(M, dtype=np.float64)
    if not np.isfinite(M).all():
        raise DataError(f, f"{key}: not finite")
    if not np.allclose(M[3], [0, 0, 0, 1], atol=1e-9):
        raise DataError(f, f"{key}: the last row must be 0 0 0 1, got {M[3].tolist()}")
    R = M[:3, :3]
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > 1e-3:
        raise DataError(f, f"{key}: the rotation part is not orthonormal (|R^T R - I| = {err:.3g}; a 4x4 camera-to-room "
                           f"rigid transform in mm is expected)")
    if np.linalg.det(R) < 0:
        raise DataError(f, f"{key}: the rotation part is a reflection (det = -1)")
    return M


def _composite_eyes(folder, seed, fps, gaze_range_deg, shared_dir, R_cam, t_cam, targets_cam) -> None:
    """The embedded conversation's eye compositor for one person of the generated session."""
    ecfg = ConversationConfig(seed=int(seed), fps=float(fps), gaze_range_deg=tuple(gaze_range_deg))
    _add_eyes(Path(folder), ecfg, str(shared_dir), R_cam, t_cam, targets=targets_cam)


def ensure_embedded_session(cache_dir, shared_dir, cfg=None, n_jobs: int | None = None) -> Path:
    """:func:`nodgaze.synth.session.ensure_session` with this layer's eyes (the compositor, the eyeball model)."""
    return ensure_session(cache_dir, shared_dir, cfg, n_jobs, composite_eyes=_composite_eyes,
                          eyeball_centres=eyeball_centres_head)


def _synthetic_config(f: Path, block: dict):
    known = set(SessionConfig.__dataclass_fields__)
    bad = sorted(set(block) - known)
    if bad:
        raise DataError(f, f"synthetic.{bad[0]}: unknown field; known: {', '.join(sorted(known))}")
    try:
        return SessionConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in block.items()})
    except Exception as e:  # noqa: BLE001 — one line naming the block
        raise DataError(f, f"synthetic: {str(e).splitlines()[0]}") from None


def _read_truth_labels(f: Path, known: set, names: set) -> None:
    with open(f, newline="") as fh:
        r = csv.DictReader(fh)
        need = {"time_s", "person", "target"}
        if r.fieldnames is None or not need <= set(r.fieldnames):
            raise DataError(f, f"header must have {', '.join(sorted(need))}, got {r.fieldnames}")
        for k, row in enumerate(r, start=2):
            if row["person"] not in names:
                raise DataError(f, f"person: unknown participant {row['person']!r} (known: {', '.join(sorted(names))})", row=k)
            if row["target"] not in known:
                raise DataError(f, f"target: unknown target {row['target']!r} (known: {', '.join(sorted(known))})", row=k)


def load_session(path, cache_dir=None, shared_dir=None, generate: bool = True) -> Session:
    """The checked :class:`Session` of a folder with ``session.yaml`` (module docstring); a synthetic
    session's recordings are generated (cached) when ``generate``."""
    p = Path(str(path)).expanduser()
    f = p / SESSION_FILE if p.is_dir() else p
    folder = f.parent
    if not f.is_file():
        raise DataError(f, "no session.yaml here")
    try:
        doc = yaml.safe_load(f.read_text())
    except yaml.YAMLError as e:
        raise DataError(f, f"not valid YAML: {str(e).splitlines()[0]}") from None
    if not isinstance(doc, dict):
        raise DataError(f, "must be a mapping with a participants list")
    _schema_error(f, doc)
    names = [q["name"] for q in doc["participants"]]
    for i, nm in enumerate(names):
        if nm in names[:i]:
            raise DataError(f, f"participants[{i}].name: {nm!r} is used twice")
        if nm == ELSEWHERE:
            raise DataError(f, f"participants[{i}].name: {ELSEWHERE!r} is reserved")
    targets = {}
    for i, t in enumerate(doc.get("targets") or []):
        if t["name"] in names or t["name"] in targets or t["name"] == ELSEWHERE:
            raise DataError(f, f"targets[{i}].name: {t['name']!r} is already a participant, a target or reserved")
        targets[t["name"]] = np.asarray(t["position_mm"], dtype=np.float64)
    synth_cfg = _synthetic_config(f, doc["synthetic"]) if doc.get("synthetic") is not None else None
    layout = None
    if synth_cfg is not None:
        layout = session_layout(synth_cfg)
    parts = []
    for i, q in enumerate(doc["participants"]):
        key = f"participants[{i}]"
        T = _check_rigid(f, f"{key}.camera_to_room", q["camera_to_room"])
        rec, speech = str(q["recording"]), q.get("speech")
        for what, val in (("recording", rec), ("speech", speech)):
            if val is None:
                continue
            if str(val).startswith(SYNTHETIC):
                if layout is None:
                    raise DataError(f, f"{key}.{what}: {val!r} needs a synthetic: block")
                nm = str(val).partition(":")[2] or q["name"]
                if nm not in layout.names:
                    raise DataError(f, f"{key}.{what}: the synthetic session has no {nm!r} (it has {', '.join(layout.names)})")
            elif not (folder / str(val)).exists():
                raise DataError(f, f"{key}.{what}: not found: {folder / str(val)}")
        if rec.startswith(SYNTHETIC):
            k = layout.names.index(rec.partition(":")[2] or q["name"])
            d = float(np.abs(T - layout.T_room_cam[k]).max())
            if d > 0.5:
                raise DataError(f, f"{key}.camera_to_room: differs from the synthetic session's camera {layout.names[k]} "
                                   f"by up to {d:.3g} (the generator's layout: nodgaze.synth.session.session_layout)")
        parts.append(Participant(q["name"], Path(rec), T, float(q.get("time_offset_s", 0.0)),
                                 None if speech is None else Path(str(speech))))
    truth = doc.get("truth")
    if truth is not None and truth != SYNTHETIC and not (folder / truth).is_file():
        raise DataError(f, f"truth: not found: {folder / truth}")
    if truth == SYNTHETIC and layout is None:
        raise DataError(f, "truth: 'synthetic' needs a synthetic: block")
    known = set(names) | set(targets) | {ELSEWHERE}
    if truth is not None and truth != SYNTHETIC:
        _read_truth_labels(folder / truth, known, set(names))
    # resolve paths (generating the synthetic recordings, once)
    gen = None
    if synth_cfg is not None and generate:
        if cache_dir is None or shared_dir is None:
            raise DataError(f, "synthetic: generating the recordings needs paths.cache_dir and paths.shared_dir")
        gen = ensure_embedded_session(cache_dir, shared_dir, synth_cfg)
    for q in parts:
        for attr in ("recording", "speech"):
            v = getattr(q, attr)
            if v is None:
                continue
            if str(v).startswith(SYNTHETIC):
                nm = str(v).partition(":")[2] or q.name
                setattr(q, attr, (gen / nm / ("speech.csv" if attr == "speech" else "")) if gen else Path(str(v)))
            else:
                setattr(q, attr, (folder / v).resolve())
    if truth == SYNTHETIC:
        truth_path = gen / "truth.csv" if gen else None
        if truth_path is not None:
            _read_truth_labels(truth_path, known, set(names))
    else:
        truth_path = None if truth is None else (folder / truth).resolve()
    return Session(f, str(doc.get("name") or folder.name), parts, targets, doc.get("fps"), truth_path,
                   doc.get("synthetic"))


# ---------------------------------------------------------------- running the participants


def _run_participant(analyze_recording, cfg_container: dict, name: str, recording: str, out_dir: str) -> dict:
    """One participant's single-recording analysis (``analyze_recording``, handed in by
    :mod:`nodgaze.analysis.tasks`) in its own process; never raises (the merge reports a participant that
    failed and goes on)."""
    _logging.basicConfig(level=_logging.INFO, format="[participant] %(levelname)s %(name)s: %(message)s")
    cfg = OmegaConf.create(cfg_container)
    cfg.input = recording
    cfg.session_participant = name  # progress as log lines, one per 10 % of the frames
    try:
        writer = ResultsWriter(out_dir)
        try:
            return {"name": name, "ok": True, **analyze_recording(cfg, writer)}
        finally:
            writer.close()
    except BaseException as e:  # noqa: BLE001 — one participant's failure must not stop the session
        log.error("participant %s failed: %s", name, e)
        return {"name": name, "ok": False, "error": f"{type(e).__name__}: {e}"}


def _analyse_participants(cfg, session: Session, out: Path, jobs: int | None, only: str | None, analyze_one) -> dict:
    todo = [q for q in session.participants if only is None or q.name == only]
    if only is not None and not todo:
        raise ConfigError("analysis.session.only", f"no participant {only!r} in {session.path} ({', '.join(session.names)})")
    n_jobs = jobs or max(1, min(len(todo), os.cpu_count() or 1))
    c = OmegaConf.to_container(cfg, resolve=True)
    c["analysis"]["progress"] = bool(c["analysis"].get("progress", True))
    log.info("analysing %d participants (%s) with %d processes", len(todo), ", ".join(q.name for q in todo), n_jobs)

    def run():
        return Parallel(n_jobs=n_jobs, backend="loky")(
            delayed(_run_participant)(analyze_one, c, q.name, str(q.recording), str(out / q.name)) for q in todo)

    if not c["analysis"]["progress"]:
        res = run()
    else:  # one bar per participant in this process, fed by the workers' progress files (PROGRESS_FILE)
        res = _with_progress_bars(run, [(q.name, out / q.name / PROGRESS_FILE) for q in todo])
    return {r["name"]: r for r in res}


PROGRESS_FILE = "progress.json"  # a participant's frames done, written by its frame loop (analysis.tasks._Progress)


def _with_progress_bars(run, files: list, poll_s: float = 0.5):
    """``run()`` in a thread while a rich progress bar per participant follows its ``progress.json``
    (``{"done", "n", "fps"}``); returns what ``run`` returns."""
    bars = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[fps]}"),
                    TimeRemainingColumn(), transient=False)
    tasks = {name: bars.add_task(f"analyse {name}", total=None, fps="waiting") for name, _ in files}

    def update():
        for name, f in files:
            try:
                d = json.loads(Path(f).read_text())
            except (OSError, ValueError):
                continue  # not started yet, or being replaced
            bars.update(tasks[name], total=d["n"], completed=d["done"], fps=f"{d['fps']:.1f} fps")

    with bars, ThreadPoolExecutor(1) as ex:
        fut = ex.submit(run)
        while not fut.done():
            update()
            wait([fut], timeout=poll_s)
        update()
        return fut.result()


# ---------------------------------------------------------------- merging


def _read_timeline(path: Path) -> dict:
    """Arrays of one participant's ``timeline.json``."""
    tl = json.loads(path.read_text())
    fr = tl["frames"]
    n = len(fr)
    R = np.full((n, 3, 3), np.nan)
    t = np.full((n, 3), np.nan)
    O = np.full((n, 2, 3), np.nan)
    G = np.full((n, 2, 3), np.nan)
    tracked = np.zeros(n, bool)
    status = []
    for i, f in enumerate(fr):
        status.append(f["status"])
        if f["tracked"] and f["head"] is not None:
            tracked[i] = True
            R[i], t[i] = f["head"]["R"], f["head"]["t_mm"]
        for k, eye in enumerate(("right", "left")):
            g = (f.get("gaze") or {}).get(eye)
            if g is not None:
                O[i, k], G[i, k] = g["origin_mm"], g["direction"]
    return {"fps": float(tl["input"]["fps"]), "n": n, "R": R, "t": t, "O": O, "G": G, "tracked": tracked,
            "status": status, "events": tl["events"], "name": tl["input"]["name"],
            "video": None}


def _read_speech(path: Path | None) -> list:
    if path is None or not Path(path).is_file():
        return []
    out = []
    with open(path, newline="") as fh:
        for k, r in enumerate(csv.DictReader(fh), start=2):
            try:
                out.append((float(r["start_s"]), float(r["end_s"])))
            except (KeyError, TypeError, ValueError):
                raise DataError(path, "expected start_s,end_s numbers", row=k) from None
    return out


def _read_truth(path: Path | None, names: list, labels: list, t0: float, fps: float, n: int) -> np.ndarray | None:
    """``(P, n)`` index into ``labels`` per session frame, -1 where unknown."""
    if path is None:
        return None
    out = np.full((len(names), n), -1, dtype=np.int64)
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            i = int(round((float(r["time_s"]) - t0) * fps))
            if 0 <= i < n:
                out[names.index(r["person"]), i] = labels.index(r["target"])
    return out


def _fill(x: np.ndarray) -> np.ndarray:
    """Forward- then back-fill NaN rows of ``(n, 3)``; the median where nothing is known."""
    x = x.copy()
    ok = np.isfinite(x).all(-1)
    if not ok.any():
        return x
    idx = np.where(ok, np.arange(len(x)), 0)
    np.maximum.accumulate(idx, out=idx)
    x = x[idx]
    first = int(np.flatnonzero(ok)[0])
    x[:first] = x[first]
    return x


def _pair_events(det: dict, gt: dict) -> dict:
    """Micro-averaged event P/R/F over the pairs (overlap F > 0.1, eq. 4.12)."""
    tp_d = tp_g = nd = ng = 0
    for key in set(det) | set(gt):
        d = np.asarray(det.get(key, []), dtype=np.int64).reshape(-1, 2)
        g = np.asarray(gt.get(key, []), dtype=np.int64).reshape(-1, 2)
        nd, ng = nd + len(d), ng + len(g)
        if len(d) and len(g):
            m = overlap_fscore(g, d) > 0.1
            tp_d += int(m.any(axis=0).sum())
            tp_g += int(m.any(axis=1).sum())
    p = tp_d / nd if nd else 0.0
    r = tp_g / ng if ng else 0.0
    return {"precision": p, "recall": r, "f1": 2 * p * r / (p + r) if p + r > 0 else 0.0, "detected": nd, "true": ng}


# a true mutual-gaze event (the truth's definition, fixed: the detector's own analysis.session.vfoa.mutual_*
# may be set differently without moving the truth it is scored against)
TRUE_MUTUAL_MIN_S = 0.2
TRUE_MUTUAL_GAP_S = 0.15


def _mutual(state: np.ndarray, names: list, min_s: float, gap_s: float, fps: float) -> dict:
    """Mutual-gaze runs per pair ``(a, b)`` lasting ``min_s`` or more, gaps up to ``gap_s`` bridged:
    ``state (P, n)`` indexes ``labels`` (people first)."""
    P = len(names)
    out = {}
    for a in range(P):
        for b in range(a + 1, P):
            m = (state[a] == b) & (state[b] == a)
            rr = runs(m, max(1, int(round(min_s * fps))), int(round(gap_s * fps)))
            out[(names[a], names[b])] = rr
    return out


def _write_nod_eval(session: Session, part_dir: Path, out_dir: Path, tl: dict, truth: np.ndarray, elsewhere: int,
                    tau: np.ndarray, fps: float) -> dict:
    """``out_dir/nod_eval/``: per participant its tracked ``<name>.pose.csv`` and analysed ``<name>.gaze.csv``,
    the true ``<name>.gestures.csv`` of its recording and ``<name>.distractors.csv`` = the runs where the truth
    has the person attending ``elsewhere`` (in the embedded session: the look-downs at the notes), in the
    participant's frames — the test folder of ``python evaluate.py experiment=nod_gaze`` (docs/nod.md)."""
    folder = out_dir / "nod_eval"
    written = 0
    for p, q in enumerate(session.participants):
        src_dir = part_dir / q.name
        poses, gazes = sorted(src_dir.glob("*.pose.csv")), sorted(src_dir.glob("*.gaze.csv"))
        rec = Path(q.recording)
        truths = sorted(rec.glob("*.gestures.csv")) if rec.is_dir() else \
            [rec.with_name(rec.stem + ".gestures.csv")] if rec.with_name(rec.stem + ".gestures.csv").is_file() else []
        if q.name not in tl or len(poses) != 1 or len(gazes) != 1 or len(truths) != 1:
            continue
        folder.mkdir(exist_ok=True)
        shutil.copyfile(poses[0], folder / f"{q.name}.pose.csv")
        shutil.copyfile(gazes[0], folder / f"{q.name}.gaze.csv")
        shutil.copyfile(truths[0], folder / f"{q.name}.gestures.csv")
        d_fps = tl[q.name]["fps"]
        with open(folder / f"{q.name}.distractors.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["start_frame", "end_frame"])
            for a, b in mask_to_intervals(truth[p] == elsewhere):
                fa = int(round((tau[a] - q.time_offset_s) * d_fps))
                fb = int(round((tau[b] + 1.0 / fps - q.time_offset_s) * d_fps)) - 1
                if fb >= 0 and fa < tl[q.name]["n"]:
                    w.writerow([max(fa, 0), min(fb, tl[q.name]["n"] - 1)])
        written += 1
    return {"nod_eval_folder": str(folder), "nod_eval_participants": written} if written else {}


def merge_session(session: Session, part_dir: Path, out_dir: Path, vc, video_grid: bool = True,
                  failed: dict | None = None) -> tuple[dict, dict]:
    """The session outputs from the participants' results in ``part_dir/<name>/`` (module docstring);
    returns ``(metrics, session_json)``."""
    names = session.names
    P = len(names)
    failed = failed or {}
    tl = {}
    for q in session.participants:
        f = part_dir / q.name / "timeline.json"
        if f.is_file():
            tl[q.name] = _read_timeline(f)
        else:
            log.error("participant %s has no timeline (%s): all its frames are lost", q.name,
                      failed.get(q.name, {}).get("error", "not analysed"))
    if not tl:
        raise DataError(part_dir, "no participant could be analysed")
    fps = float(session.fps or next(iter(tl.values()))["fps"])
    offs = {q.name: q.time_offset_s for q in session.participants}
    t0 = min(offs.values())
    t1 = max(offs[k] + v["n"] / v["fps"] for k, v in tl.items())
    n = int(round((t1 - t0) * fps))
    tau = t0 + np.arange(n) / fps
    labels = names + list(session.targets) + [ELSEWHERE]
    # per person, on the session frames, in the room frame
    eye = np.full((P, n, 3), np.nan)
    head_dir = np.full((P, n, 3), np.nan)
    gaze_dir = np.full((P, n, 3), np.nan)
    gaze_any = np.full((P, n, 3), np.nan)
    tracked = np.zeros((P, n), bool)
    covered = np.zeros((P, n), bool)
    lost_status = {}
    for p, q in enumerate(session.participants):
        d = tl.get(q.name)
        if d is None:
            continue
        j = np.rint((tau - q.time_offset_s) * d["fps"]).astype(np.int64)
        ok = (j >= 0) & (j < d["n"])
        covered[p] = ok
        jj = np.clip(j, 0, d["n"] - 1)
        R_rc, t_rc = q.T_room_cam[:3, :3], q.T_room_cam[:3, 3]
        Rr = np.einsum("ij,njk->nik", R_rc, d["R"][jj])
        tr = d["t"][jj] @ R_rc.T + t_rc
        tk = d["tracked"][jj] & ok
        tracked[p] = tk
        head_dir[p] = np.where(tk[:, None], Rr[:, :, 2], np.nan)
        O = d["O"][jj] @ R_rc.T + t_rc
        G = np.einsum("ij,nej->nei", R_rc, d["G"][jj])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # frames without any eye: NaN, as meant
            g = np.nanmean(G, axis=1)
            o = np.nanmean(O, axis=1)
        g_ok = np.isfinite(g).all(-1) & tk
        # the eye midpoint in the head frame (median over frames with gaze), for frames without gaze
        if g_ok.any():
            m_head = np.nanmedian(np.einsum("nji,nj->ni", Rr[g_ok], o[g_ok] - tr[g_ok]), axis=0)
        else:
            m_head = np.array([0.0, 35.0, 40.0])  # ours: the SFM mean face's eye midpoint, roughly
        e = tr + np.einsum("nij,j->ni", np.where(tk[:, None, None], Rr, np.nan), m_head)
        e[g_ok] = o[g_ok]
        eye[p] = np.where(tk[:, None], e, np.nan)
        gn = g / np.linalg.norm(np.where(np.isfinite(g), g, 1.0), axis=-1, keepdims=True)
        cosgh = np.einsum("ni,ni->n", np.nan_to_num(gn), np.nan_to_num(head_dir[p]))
        g_ok &= cosgh > np.cos(np.radians(vc.max_gaze_head_deg))
        gaze_any[p] = np.where(g_ok[:, None], gn, np.nan)  # every estimate: the gaze-only contrast
        both = np.isfinite(G).all(-1).all(-1)
        cos_lr = np.einsum("ni,ni->n", np.nan_to_num(G[:, 0]), np.nan_to_num(G[:, 1]))
        g_ok &= ~both | (cos_lr >= np.cos(np.radians(vc.max_eye_disagreement_deg)))
        gaze_dir[p] = np.where(g_ok[:, None], gn, np.nan)
        lost_status[q.name] = sum(1 for s in d["status"] if s.startswith("bad_frame"))
    # candidates: the others' eye midpoints (held where they are lost), the named targets
    eye_filled = np.stack([_fill(eye[p]) for p in range(P)])
    tpos = np.array(list(session.targets.values())).reshape(-1, 3)
    src = np.full((P, n), "none", dtype=object)
    state = {"fused": np.full((P, n), -1), "head": np.full((P, n), -1), "fused_raw": np.full((P, n), -1),
             "gaze_only": np.full((P, n), -1)}
    margin = {k: np.full((P, n), np.nan) for k in ("fused", "head", "gaze_only")}
    for p in range(P):
        others = [q for q in range(P) if q != p]
        cand = np.concatenate([eye_filled[others].transpose(1, 0, 2), np.broadcast_to(tpos, (n, len(tpos), 3))], axis=1)
        cidx = np.array(others + list(range(P, P + len(tpos))) + [len(labels) - 1])  # candidate -> label
        ok_h = tracked[p]
        ref = np.nanmedian(head_dir[p][ok_h], axis=0) if ok_h.any() else np.array([0.0, 0.0, 1.0])
        ref = ref / np.linalg.norm(ref)
        implied = np.full((n, 3), np.nan)
        if ok_h.any():
            implied[ok_h] = implied_gaze_from_head(head_dir[p][ok_h], ref, vc.k_pan, vc.k_tilt)
        g_ok = np.isfinite(gaze_dir[p]).all(-1)
        fused = np.where(g_ok[:, None], gaze_dir[p], implied)
        sig = np.where(g_ok, vc.sigma_gaze_deg, np.where(ok_h, vc.sigma_head_deg, np.nan))
        src[p] = np.where(g_ok, "gaze", np.where(ok_h, "head", "none"))
        org = _fill(eye[p])
        ga_ok = np.isfinite(gaze_any[p]).all(-1)
        for key, direction, s in (("fused", fused, sig), ("head", implied, np.where(ok_h, vc.sigma_head_deg, np.nan)),
                                  ("gaze_only", gaze_any[p], np.where(ga_ok, vc.sigma_gaze_deg, np.nan))):
            th = angles_to_candidates(org, direction, cand)
            st, mg = decode_vfoa(th, s, vc, fps)
            state[key][p], margin[key][p] = cidx[st], mg
            if key == "fused":
                st_raw, _ = decode_vfoa(th, s, vc, fps, smooth=False)
                state["fused_raw"][p] = cidx[st_raw]
    # speech activity (recording time -> session frames)
    speaking = np.zeros((P, n), bool)
    have_speech = np.zeros(P, bool)
    for p, q in enumerate(session.participants):
        segs = _read_speech(q.speech)
        have_speech[p] = q.speech is not None
        for a, b in segs:
            speaking[p] |= (tau >= a + q.time_offset_s) & (tau < b + q.time_offset_s)
    # mutual gaze and nods
    mutual = _mutual(state["fused"], names, vc.mutual_min_s, vc.mutual_gap_s, fps)
    mutual_head = _mutual(state["head"], names, vc.mutual_min_s, vc.mutual_gap_s, fps)
    nods = []
    for p, q in enumerate(session.participants):
        d = tl.get(q.name)
        if d is None:
            continue
        for e in d["events"]:
            if e["label"] != "nod" or e["mode"] != "offline":
                continue
            a = int(round((e["start_frame"] / d["fps"] + q.time_offset_s - t0) * fps))
            b = int(round((e["end_frame"] / d["fps"] + q.time_offset_s - t0) * fps))
            a, b = max(a, 0), min(max(b, a), n - 1)
            st = state["fused"][p, a:b + 1]
            att = labels[int(np.bincount(st[st >= 0], minlength=len(labels)).argmax())] if (st >= 0).any() else None
            spk = None
            if have_speech.any():
                share = speaking[:, a:b + 1].mean(axis=1)
                share[p] = 0.0  # whom the nodder answers: another speaker
                spk = names[int(share.argmax())] if share.max() >= 0.5 else None
            nods.append({"person": q.name, "start_frame": a, "end_frame": b, "start_s": float(tau[a]),
                         "end_s": float(tau[b] + 1 / fps), "attended": att, "speaker": spk})
    # metrics
    metrics: dict = {"session_participants": P, "session_frames": n, "session_fps": fps,
                     "session_failed_participants": ",".join(sorted(set(names) - set(tl))) or "none"}
    looks = np.zeros((P, len(labels)))
    for p in range(P):
        st = state["fused"][p][covered[p]]
        if len(st):
            looks[p] = np.bincount(st[st >= 0], minlength=len(labels)) / len(st)
        metrics[f"vfoa_gaze_share/{names[p]}"] = float((src[p][covered[p]] == "gaze").mean()) if covered[p].any() else 0.0
    truth = _read_truth(session.truth, names, labels, t0, fps, n)
    truth_mutual = None
    if truth is not None:
        acc, acc_h, acc_raw, base, acc_g = [], [], [], [], []
        for p in range(P):
            m = (truth[p] >= 0) & covered[p]
            if not m.any():
                continue
            a = float((state["fused"][p][m] == truth[p][m]).mean())
            ah = float((state["head"][p][m] == truth[p][m]).mean())
            ar = float((state["fused_raw"][p][m] == truth[p][m]).mean())
            ag = float((state["gaze_only"][p][m] == truth[p][m]).mean())
            metrics[f"vfoa_gaze_only_accuracy/{names[p]}"] = ag
            acc_g.append(ag)
            bb = float(np.bincount(truth[p][m]).max() / m.sum())  # always the person's most frequent target
            metrics.update({f"vfoa_accuracy/{names[p]}": a, f"vfoa_head_accuracy/{names[p]}": ah,
                            f"vfoa_unsmoothed_accuracy/{names[p]}": ar, f"vfoa_majority_baseline_accuracy/{names[p]}": bb})
            acc.append(a), acc_h.append(ah), acc_raw.append(ar), base.append(bb)
        if acc:
            metrics.update({"vfoa_accuracy": float(np.mean(acc)), "vfoa_head_accuracy": float(np.mean(acc_h)),
                            "vfoa_unsmoothed_accuracy": float(np.mean(acc_raw)),
                            "vfoa_gaze_only_accuracy": float(np.mean(acc_g)),
                            "vfoa_majority_baseline_accuracy": float(np.mean(base))})
        metrics.update(_write_nod_eval(session, part_dir, out_dir, tl, truth, labels.index(ELSEWHERE), tau, fps))
        truth_mutual = _mutual(truth, names, TRUE_MUTUAL_MIN_S, TRUE_MUTUAL_GAP_S, fps)
        for tag, det in (("mutual_gaze", mutual), ("mutual_gaze_head", mutual_head)):
            e = _pair_events(det, truth_mutual)
            metrics.update({f"{tag}_event_f1": e["f1"], f"{tag}_event_precision": e["precision"],
                            f"{tag}_event_recall": e["recall"], f"{tag}_events": e["detected"]})
        metrics["true_mutual_gaze_events"] = sum(len(v) for v in truth_mutual.values())
        ok = [nd for nd in nods if nd["attended"] is not None]
        if ok:
            hit = []
            for nd in ok:
                t = truth[names.index(nd["person"]), nd["start_frame"]:nd["end_frame"] + 1]
                t = t[t >= 0]
                if len(t):
                    hit.append(labels[int(np.bincount(t).argmax())] == nd["attended"])
            if hit:
                metrics["nod_attended_accuracy"] = float(np.mean(hit))
    metrics["mutual_gaze_events"] = sum(len(v) for v in mutual.values())
    # per-person results of the single-recording analyses
    f1s = []
    for q in session.participants:
        mf = part_dir / q.name / "metrics.json"
        if mf.is_file():
            m = json.loads(mf.read_text())
            for k in ("nod_event_f1", "gaze_mean_error_deg", "pose_mean_error_deg", "tracked_ratio", "bad_frames", "fps"):
                if m.get(k) is not None:
                    metrics[f"{k}/{q.name}"] = m[k]
            if m.get("nod_event_f1") is not None:
                f1s.append(m["nod_event_f1"])
    if f1s:
        metrics["nod_event_f1"] = float(np.mean(f1s))
    # outputs
    sj = {"schema": "nodgaze.session_result/1", "session": session.name, "path": str(session.path), "fps": fps,
          "participants": names, "targets": {k: v.tolist() for k, v in session.targets.items()}, "labels": labels,
          "frames": [{"frame": i, "time_s": round(float(tau[i]), 4),
                      "people": {names[p]: {"vfoa": labels[state["fused"][p, i]] if state["fused"][p, i] >= 0 else None,
                                            "margin_deg": None if not np.isfinite(margin["fused"][p, i])
                                            else round(float(margin["fused"][p, i]), 2),
                                            "source": src[p, i], "tracked": bool(tracked[p, i]),
                                            "vfoa_head": labels[state["head"][p, i]] if state["head"][p, i] >= 0 else None,
                                            "speaking": bool(speaking[p, i]) if have_speech[p] else None}
                                 for p in range(P) if covered[p, i]}} for i in range(n)],
          "mutual_gaze": [{"a": a, "b": b, "start_frame": s, "end_frame": e, "start_s": float(tau[s]),
                           "end_s": float(tau[e] + 1 / fps)} for (a, b), rr in mutual.items() for s, e in rr],
          "nods": nods,
          "looks": {names[p]: {labels[c]: float(looks[p, c]) for c in range(len(labels))} for p in range(P)},
          "failed": {k: v.get("error") for k, v in failed.items() if not v.get("ok", True)}}
    (out_dir / "session.json").write_text(json.dumps(sj, separators=(",", ":")))
    with open(out_dir / "session.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "time_s", "person", "tracked", "source", "vfoa", "margin_deg", "vfoa_head",
                    "margin_head_deg", "speaking"])
        for i in range(n):
            for p in range(P):
                if not covered[p, i]:
                    continue
                w.writerow([i, f"{tau[i]:.4f}", names[p], int(tracked[p, i]), src[p, i],
                            labels[state["fused"][p, i]], "" if not np.isfinite(margin["fused"][p, i]) else f"{margin['fused'][p, i]:.2f}",
                            labels[state["head"][p, i]], "" if not np.isfinite(margin["head"][p, i]) else f"{margin['head'][p, i]:.2f}",
                            int(speaking[p, i]) if have_speech[p] else ""])
    figs = {"looks": (names, labels, looks), "state": state["fused"], "truth": truth, "nods": nods, "tau": tau,
            "speaking": speaking if have_speech.any() else None, "margin": margin["fused"], "src": src}
    return metrics, {"json": sj, "figs": figs, "tl": tl, "covered": covered}


def _looks_figure(names, labels, looks):
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(labels), 1.0 + 0.7 * len(names)))
    im = ax.imshow(looks, vmin=0, vmax=max(0.5, float(looks.max())), cmap="viridis")
    ax.set_xticks(range(len(labels)), labels)
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel("looks at")
    ax.set_ylabel("who")
    for p in range(len(names)):
        for c in range(len(labels)):
            ax.text(c, p, f"{100 * looks[p, c]:.0f}%", ha="center", va="center",
                    color="white" if looks[p, c] < 0.35 else "black", fontsize=8)
    fig.colorbar(im, ax=ax, label="share of time")
    ax.set_title("who looks at whom (VFOA, share of the session)")
    return fig


def _strip_figure(names, labels, state, truth, nods, tau, speaking):
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    cols = plt.get_cmap("tab10").colors[:len(labels) - 1] + ((0.8, 0.8, 0.8),)
    cmap = ListedColormap(cols)
    P = len(names)
    rows = 2 if truth is not None else 1
    fig, axes = plt.subplots(P, 1, figsize=(10, 0.9 * rows * P + 1), sharex=True, squeeze=False)
    ext = [tau[0], tau[-1] + (tau[1] - tau[0] if len(tau) > 1 else 1), 0, rows]
    for p, ax in enumerate(axes[:, 0]):
        img = [np.where(state[p] >= 0, state[p], len(labels) - 1)]
        ylab = ["estimate"]
        if truth is not None:
            img.append(np.where(truth[p] >= 0, truth[p], len(labels) - 1))
            ylab.append("truth")
        ax.imshow(np.array(img[::-1]), aspect="auto", cmap=cmap, vmin=-0.5, vmax=len(labels) - 0.5, extent=ext,
                  interpolation="nearest")
        ax.set_yticks(np.arange(rows) + 0.5, ylab)
        ax.set_ylabel(names[p], rotation=0, ha="right", va="center", fontweight="bold")
        for nd in nods:
            if nd["person"] == names[p]:
                ax.axvspan(nd["start_s"], nd["end_s"], ymin=0.0, ymax=1.0, fill=False, edgecolor="k", hatch="///", lw=0.8)
        if speaking is not None:
            on = speaking[p]
            ax.fill_between(tau, rows - 0.12, rows, where=on, color="k", step="post")
    axes[-1, 0].set_xlabel("session time (s)")
    fig.legend(handles=[Patch(color=cols[c], label=labels[c]) for c in range(len(labels))]
               + [Patch(fill=False, hatch="///", label="nod"), Patch(color="k", label="speaking (top bar)")],
               loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=min(len(labels) + 2, 8), fontsize=8)
    fig.suptitle("attention per person (VFOA)", y=1.06)
    return fig


def _video_grid(session: Session, part_dir: Path, out_dir: Path, info: dict) -> dict:
    """``session_grid.mp4``: every participant's annotated video tiled, the VFOA written on each view."""
    sj, tl, covered = info["json"], info["tl"], info["covered"]
    caps, idx = {}, {}
    for q in session.participants:
        f = part_dir / q.name / f"{tl[q.name]['name']}_analysis.mp4" if q.name in tl else None
        if f is not None and f.is_file():
            caps[q.name], idx[q.name] = cv2.VideoCapture(str(f)), -1
    if not caps:
        return {"video_grid": "no participant video"}
    W, H = 480, 360
    cols = 2 if len(session.participants) <= 4 else 3
    rows = int(np.ceil(len(session.participants) / cols))
    path = out_dir / "session_grid.mp4"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), sj["fps"], (cols * W, rows * H))
    last = {k: np.zeros((H, W, 3), np.uint8) for k in session.names}
    offs = {q.name: q.time_offset_s for q in session.participants}
    written = 0
    for i, fr in enumerate(sj["frames"]):
        grid = np.zeros((rows * H, cols * W, 3), np.uint8)
        for p, name in enumerate(session.names):
            if name in caps and covered[p, i]:
                d = tl[name]
                j = int(round((fr["time_s"] - offs[name]) * d["fps"]))
                while idx[name] < j:
                    ok, img = caps[name].read()
                    idx[name] += 1
                    if not ok:
                        break
                    last[name] = cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)
            tile = last[name].copy()
            r = fr["people"].get(name)
            txt = f"{name}: not in view" if r is None else \
                f"{name} -> {r['vfoa']} ({r['source']}" + ("" if r["margin_deg"] is None else f", {r['margin_deg']:.0f} deg") + ")"
            cv2.rectangle(tile, (0, H - 30), (W, H), (0, 0, 0), -1)
            cv2.putText(tile, txt, (8, H - 9), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 255, 255), 1, cv2.LINE_AA)
            if r is not None and r.get("speaking"):
                cv2.putText(tile, "SPEAKING", (W - 110, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 255), 2, cv2.LINE_AA)
            y, x = divmod(p, cols)
            grid[y * H:(y + 1) * H, x * W:(x + 1) * W] = tile
        vw.write(grid)
        written += 1
    vw.release()
    for c in caps.values():
        c.release()
    return {"video_grid": str(path), "video_grid_frames": written}


def analyze_session(cfg, writer, session: Session, a, analyze_one) -> dict:
    """Analyse every participant (in parallel) with ``analyze_one(cfg, writer)`` (the single-recording
    task, a module-level function) and merge (module docstring); ``a`` = the AnalysisConfig."""
    sc = a.session
    out = writer.run_dir
    part_dir = Path(sc.participants_dir).expanduser() if sc.participants_dir else out / "participants"
    writer.write_metrics({"input": str(session.path), "input_kind": "session", "session_participants": len(session.names),
                          "session_names": ",".join(session.names)}, tensorboard=False)
    results = {}
    if not sc.participants_dir:
        results = _analyse_participants(cfg, session, part_dir, sc.jobs, sc.only, analyze_one)
        bad = {k: v["error"] for k, v in results.items() if not v.get("ok")}
        if bad:
            writer.write_metrics({f"error/{k}": v for k, v in bad.items()}, tensorboard=False)
        if sc.only is not None:
            return {"session_only": sc.only, "session_participant_ok": bool(results[sc.only].get("ok"))}
    metrics, info = merge_session(session, part_dir, out, sc.vfoa, sc.video_grid, results)
    names, labels, looks = info["figs"]["looks"]
    writer.save_figure(_looks_figure(names, labels, looks), "looks.png", tag="session/looks")
    f = info["figs"]
    writer.save_figure(_strip_figure(names, labels, f["state"], f["truth"], f["nods"], f["tau"], f["speaking"]),
                       "attention.png", tag="session/attention")
    if sc.video_grid and a.video:
        try:
            metrics.update(_video_grid(session, part_dir, out, info))
        except Exception as e:  # noqa: BLE001 — the video must not lose the session results
            log.error("session video grid not written: %s", e)
            metrics["video_grid_error"] = str(e)
    writer.write_metrics(metrics, tensorboard=False)
    return metrics
