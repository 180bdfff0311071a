"""Sessions (``python analyze.py input=<session folder>``, docs/analysis.md "Sessions"): the session.yaml
checks, the VFOA model and its HMM, the merge on timelines made from the embedded session's truth, a tiny
generated 2-person session end to end with one participant's frames corrupted, and (slow) the embedded
4-person session against its truth."""

from __future__ import annotations

import csv
import itertools
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from nodgaze.analysis.session import load_session, merge_session
from nodgaze.analysis.vfoa import (VFOAConfig, direction_from_yawpitch, implied_gaze_from_head, runs, viterbi,
                                   yawpitch_room)
from nodgaze.core.errors import DataError

from test_analyze import _analyze  # the one compose-and-run helper of the analysis tests

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "session"
FAST = ["headpose.fitting_synchronous=true", "analysis.progress=false", "headpose.tsdf.resolution=[64,64,64]",
        "headpose.tsdf.min_weight=5"]


# ------------------------------------------------------------------ session.yaml checks


def _example_doc() -> dict:
    return yaml.safe_load((EXAMPLE / "session.yaml").read_text())


def _write(tmp_path: Path, doc: dict) -> Path:
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(doc))
    return tmp_path


def _real_doc(tmp_path: Path) -> dict:
    """A non-synthetic session whose recordings exist (empty folders suffice for the checks)."""
    doc = _example_doc()
    del doc["synthetic"], doc["truth"]
    for q in doc["participants"]:
        (tmp_path / q["name"]).mkdir(exist_ok=True)
        q["recording"] = q["name"]
        del q["speech"]
    return doc


def test_example_session_matches_the_generator():
    """The tracked example states the generator's own layout (a mismatch would be refused at start)."""
    from nodgaze.synth.session import SessionConfig, session_layout

    s = load_session(EXAMPLE, generate=False)
    lay = session_layout(SessionConfig(**_example_doc()["synthetic"]))
    assert s.names == lay.names
    for q, T in zip(s.participants, lay.T_room_cam):
        assert np.abs(q.T_room_cam - T).max() < 1e-3
    assert set(s.targets) == set(lay.targets)


@pytest.mark.parametrize("case, field", [
    ("missing_recording", "participants[1].recording"),
    ("bad_matrix", "participants[2].camera_to_room"),
    ("reflection", "participants[0].camera_to_room"),
    ("short_matrix", "participants[1].camera_to_room"),
    ("unknown_key", "targets[0]"),
    ("duplicate_name", "participants[1].name"),
    ("missing_field", "participants[3]"),
])
def test_wrong_session_yaml_names_file_and_field(tmp_path, case, field):
    doc = _real_doc(tmp_path)
    ps = doc["participants"]
    if case == "missing_recording":
        ps[1]["recording"] = "no_such_folder"
    elif case == "bad_matrix":
        ps[2]["camera_to_room"][0][0] = 2.0
    elif case == "reflection":
        ps[0]["camera_to_room"] = [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    elif case == "short_matrix":
        ps[1]["camera_to_room"].pop()
    elif case == "unknown_key":
        doc["targets"][0]["positon_mm"] = doc["targets"][0].pop("position_mm")
    elif case == "duplicate_name":
        ps[1]["name"] = ps[0]["name"]
    elif case == "missing_field":
        del ps[3]["camera_to_room"]
    with pytest.raises(DataError) as e:
        load_session(_write(tmp_path, doc), generate=False)
    msg = str(e.value)
    assert "\n" not in msg and "session.yaml" in msg and field in msg, msg


def test_unknown_target_in_truth(tmp_path):
    doc = _real_doc(tmp_path)
    doc["truth"] = "truth.csv"
    (tmp_path / "truth.csv").write_text("frame,time_s,person,target\n0,0.0,p1,p2\n1,0.0667,p1,teapot\n")
    with pytest.raises(DataError) as e:
        load_session(_write(tmp_path, doc), generate=False)
    msg = str(e.value)
    assert "truth.csv (row 3)" in msg and "teapot" in msg and "cup" in msg, msg


def test_a_wrong_session_stops_the_command_with_one_line(tmp_path):
    doc = _real_doc(tmp_path)
    doc["participants"][2]["camera_to_room"][1][1] = 5.0
    folder = _write(tmp_path, doc)
    r = subprocess.run([str(ROOT / ".venv" / "bin" / "python"), str(ROOT / "analyze.py"), f"input={folder}",
                        f"hydra.run.dir={tmp_path / 'run'}"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 2
    err = [ln for ln in r.stderr.splitlines() if "session.yaml" in ln]
    assert len(err) == 1 and "participants[2].camera_to_room" in err[0], r.stderr[-2000:]
    assert not (tmp_path / "run" / "participants").exists()  # stopped before analysing anyone


# ------------------------------------------------------------------ the VFOA model


def test_viterbi_is_the_most_likely_path():
    rng = np.random.default_rng(0)
    ll = rng.normal(size=(6, 3)) * 2
    ls, lw = np.log(0.8), np.log(0.1)
    best, path = -np.inf, None
    for s in itertools.product(range(3), repeat=6):
        v = ll[0, s[0]] + sum(ll[i, s[i]] + (ls if s[i] == s[i - 1] else lw) for i in range(1, 6))
        if v > best:
            best, path = v, s
    assert tuple(viterbi(ll, ls, lw)) == path


def test_head_gaze_ratio_round_trip():
    """A head turned by k x the gaze shift (Ba & Odobez) implies that gaze again."""
    rng = np.random.default_rng(1)
    ref = direction_from_yawpitch(np.radians([10.0, -5.0]))
    g = np.radians(rng.uniform([-60, -40], [60, 30], size=(50, 2)))
    r = yawpitch_room(ref)
    head = direction_from_yawpitch(r + (g - r) * [0.7, 0.5])
    back = yawpitch_room(implied_gaze_from_head(head, ref, 0.7, 0.5))
    assert np.abs(back - g).max() < 1e-9


def test_runs_bridge_gaps_and_drop_short():
    m = np.array([0, 1, 1, 0, 1, 1, 0, 0, 0, 1, 0], bool)
    assert runs(m, 1, 1) == [(1, 5), (9, 9)]
    assert runs(m, 2, 1) == [(1, 5)]
    assert runs(m, 2, 0) == [(1, 2), (4, 5)]


# ------------------------------------------------------------------ the merge on timelines made from the truth


def _truth_session(tmp_path: Path, gaze_noise_deg: float, lost: dict | None = None, cfg=None):
    """Participants' timelines from the embedded session's true poses and fixations (no pixels): gaze =
    the true visual axis + ``gaze_noise_deg`` (per axis) noise; ``lost = {person: (a, b)}`` frames lost;
    ``cfg`` a :class:`SessionConfig` (default 12 s of the default session)."""
    from nodgaze.analysis.timeline import build_timeline, write_timeline
    from nodgaze.synth.session import SessionConfig, _fixation_points, _head_poses, _write_truth, session_schedule

    cfg = cfg or SessionConfig(duration_s=12.0)
    sched = session_schedule(cfg)
    poses = _head_poses(cfg, sched)
    mid = np.array([0.0, 35.0, 45.0])
    fix = _fixation_points(cfg, sched, poses, [mid] * cfg.people)
    lay = sched["layout"]
    n = sched["n"]
    rng = np.random.default_rng(5)
    gen = tmp_path / "gen"
    parts = tmp_path / "participants"
    for p, name in enumerate(lay.names):
        (gen / name).mkdir(parents=True)
    _write_truth(gen, cfg, sched)
    for p, name in enumerate(lay.names):
        R_room, t_room, R_cam, t_cam = poses[p]
        T = lay.T_room_cam[p]
        E_cam = t_cam + np.einsum("nij,j->ni", R_cam, mid)
        F_cam = (fix[p] - T[:3, 3]) @ T[:3, :3]
        g = F_cam - E_cam
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        G = np.stack([g, g], 1) + np.radians(gaze_noise_deg) * rng.standard_normal((n, 2, 3))
        G /= np.linalg.norm(G, axis=-1, keepdims=True)
        O = np.stack([E_cam, E_cam], 1)
        tracked = np.ones(n, bool)
        status = ["tracked"] * n
        if lost and name in lost:
            a, b = lost[name]
            tracked[a:b] = False
            for i in range(a, b):
                status[i] = "bad_frame: unreadable"
            G[a:b] = np.nan
        events = [{"label": "nod", "mode": "offline", "start_frame": gg.start_frame, "end_frame": gg.end_frame}
                  for gg in sched["gestures"][p]]
        tl = build_timeline(name=name, kind="rgbd_folder", path=name, fps=cfg.fps, width=640, height=480,
                            pose_method="headfusion", time_s=np.arange(n) / cfg.fps, tracked=tracked, status=status,
                            R=np.where(tracked[:, None, None], R_cam, np.nan), t=np.where(tracked[:, None], t_cam, np.nan),
                            gaze_origin=O, gaze_dir=G, events=events, models={}, complete=True, frames_total=n)
        (parts / name).mkdir(parents=True)
        write_timeline(parts / name / "timeline.json", tl)
    doc = _example_doc()
    doc["synthetic"] = {"duration_s": 12.0}
    for q in doc["participants"]:
        q["recording"], q["speech"] = q["name"], f"gen/{q['name']}/speech.csv"
        (tmp_path / q["name"]).mkdir()
    doc["truth"] = "gen/truth.csv"
    del doc["synthetic"]
    s = load_session(_write(tmp_path, doc), generate=False)
    return s, parts, sched


@pytest.fixture(scope="module")
def truth_merge(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("merge")
    s, parts, sched = _truth_session(tmp, 6.0)
    out = tmp / "out"
    out.mkdir()
    m, info = merge_session(s, parts, out, VFOAConfig(), video_grid=False)
    return m, info, out, sched


def test_merge_recovers_who_looks_at_whom(truth_merge):
    """True head poses and gaze with 6 deg noise: VFOA near the truth, far above the majority answer;
    head pose alone (fixed ratios against the generator's per-person ones) above the majority answer too."""
    m, info, out, _ = truth_merge
    assert m["vfoa_accuracy"] > 0.9, m
    assert m["vfoa_accuracy"] > m["vfoa_majority_baseline_accuracy"] + 0.3
    assert m["vfoa_head_accuracy"] > m["vfoa_majority_baseline_accuracy"] + 0.15
    assert m["true_mutual_gaze_events"] >= 3
    assert m["mutual_gaze_event_f1"] > 0.8
    sj = json.loads((out / "session.json").read_text())
    assert sj["participants"] == ["p1", "p2", "p3", "p4"] and len(sj["frames"]) == m["session_frames"]
    assert all(nd["attended"] is not None and "speaker" in nd for nd in sj["nods"])
    # the nods of the generator are made looking at the speaker: the merged nods say so
    assert m["nod_attended_accuracy"] > 0.8
    rows = list(csv.DictReader(open(out / "session.csv")))
    assert len(rows) == 4 * m["session_frames"]
    # gaze where the two (independently noisy) eyes agree within 20 deg and the mean is within 60 deg of the
    # face (the fabricated eyes lead the head by more in big shifts), head pose elsewhere
    share = np.mean([r["source"] == "gaze" for r in rows])
    assert 0.6 < share < 0.98 and {r["source"] for r in rows} == {"gaze", "head"}


def test_the_true_mutual_gaze_events_do_not_move_with_the_detectors_settings(tmp_path, truth_merge):
    """The truth's mutual-gaze events have one fixed definition (0.2 s, gaps of 0.15 s bridged): a detector
    that asks for longer events finds fewer, scored against the same true events."""
    from dataclasses import replace

    m0, _, _, _ = truth_merge
    s, parts, _ = _truth_session(tmp_path, 6.0)
    out = tmp_path / "out"
    out.mkdir()
    m, _ = merge_session(s, parts, out, replace(VFOAConfig(), mutual_min_s=1.5, mutual_gap_s=0.0), video_grid=False)
    assert m["true_mutual_gaze_events"] == m0["true_mutual_gaze_events"]
    assert m["mutual_gaze_events"] < m0["mutual_gaze_events"], (m["mutual_gaze_events"], m0["mutual_gaze_events"])


def test_eyes_that_disagree_are_not_used(tmp_path):
    """25 deg noise per eye: the two eyes disagree by more than 20 deg on most frames, so the VFOA falls
    back to head pose there and stays as good as head pose alone."""
    s, parts, _ = _truth_session(tmp_path, 25.0)
    out = tmp_path / "out"
    out.mkdir()
    m, _ = merge_session(s, parts, out, VFOAConfig(), video_grid=False)
    assert all(m[f"vfoa_gaze_share/{p}"] < 0.35 for p in ("p1", "p2", "p3", "p4")), m
    assert m["vfoa_accuracy"] > m["vfoa_head_accuracy"] - 0.05


def _lookdown_accuracy(tmp_path: Path, cfg) -> tuple[float, int]:
    """The merge on true poses and the *true* gaze (no noise): the share of the look-down frames (truth
    ``elsewhere``) decided as ``elsewhere``, and their number."""
    s, parts, _ = _truth_session(tmp_path, 0.0, cfg=cfg)
    out = tmp_path / "out"
    out.mkdir()
    merge_session(s, parts, out, VFOAConfig(), video_grid=False)
    truth = {(r["frame"], r["person"]): r["target"] for r in csv.DictReader(open(tmp_path / "gen" / "truth.csv"))}
    look = [r for r in csv.DictReader(open(out / "session.csv")) if truth[(r["frame"], r["person"])] == "elsewhere"]
    return float(np.mean([r["vfoa"] == "elsewhere" for r in look])) if look else float("nan"), len(look)


def test_a_look_down_at_ones_notes_is_decidable(tmp_path):
    """The session's layout lets a VFOA tell a look-down at one's notes (truth ``elsewhere``) from the cup:
    with the true gaze (20 s of seed 0, 51 look-down person-frames) the default layout decides them as
    ``elsewhere`` (measured 1.00); the notes 480 mm from the head (the layout before) lie 16 deg from the cup
    seen from the eyes, inside the 22-deg ``elsewhere`` radius, and the true gaze reads the cup there
    (measured 0.00; docs/analysis.md, 'Measured on the embedded session')."""
    from dataclasses import replace

    from nodgaze.synth.session import SessionConfig

    cfg = SessionConfig(duration_s=20.0)
    acc, n = _lookdown_accuracy(tmp_path / "default", cfg)
    acc_before, n_before = _lookdown_accuracy(tmp_path / "before", replace(cfg, notes_distance_mm=480.0))
    assert n >= 30 and n_before == n, (n, n_before)
    assert acc > 0.9 and acc_before < 0.2, (acc, acc_before)


def test_lost_frames_fall_back_and_others_are_untouched(tmp_path, truth_merge):
    s, parts, _ = _truth_session(tmp_path, 6.0, lost={"p2": (40, 90)})
    out = tmp_path / "out"
    out.mkdir()
    m, info = merge_session(s, parts, out, VFOAConfig(), video_grid=False)
    ref = truth_merge[0]
    for q in ("p1", "p3", "p4"):  # the others' estimates do not depend on p2's gaze (only on p2's held position)
        assert abs(m[f"vfoa_accuracy/{q}"] - ref[f"vfoa_accuracy/{q}"]) < 0.08
    rows = [r for r in csv.DictReader(open(out / "session.csv")) if r["person"] == "p2"]
    assert {rows[i]["source"] for i in range(40, 90)} == {"none"} and rows[10]["source"] == "gaze"


# ------------------------------------------------------------------ end to end


def test_tiny_session_end_to_end_with_a_corrupt_participant(tmp_path, shared_dir):
    """Two people, 4 s at 10 fps, generated (cached); p2's frames 10-14 are unreadable: they are lost
    frames of p2, p1 is analysed as without them, and the session is written."""
    from nodgaze.analysis.session import ensure_embedded_session
    from nodgaze.synth.session import SessionConfig, session_layout

    cfg = SessionConfig(people=2, duration_s=4.0, fps=10.0)
    src = ensure_embedded_session(ROOT / "data" / "cache", shared_dir, cfg)
    sess = tmp_path / "sess"
    for name in ("p1", "p2"):
        shutil.copytree(src / name, sess / name)
    for i in range(10, 15):
        (sess / "p2" / "rgb" / f"{i:06d}.png").write_bytes(b"not a png")
    shutil.copy(src / "truth.csv", sess / "truth.csv")
    lay = session_layout(cfg)
    doc = {"participants": [{"name": nm, "recording": nm, "speech": f"{nm}/speech.csv",
                             "camera_to_room": lay.T_room_cam[k].tolist()} for k, nm in enumerate(lay.names)],
           "targets": [{"name": k, "position_mm": v.tolist()} for k, v in lay.targets.items()], "truth": "truth.csv"}
    _write(sess, doc)
    out = tmp_path / "run"
    m = _analyze([f"input={sess}", "analysis.session.jobs=2", *FAST], out)
    assert m["session_failed_participants"] == "none"
    assert m["bad_frames/p2"] == 5 and m["bad_frames/p1"] == 0
    assert m["tracked_ratio/p1"] == 1.0
    rows = list(csv.DictReader(open(out / "session.csv")))
    p2 = [r for r in rows if r["person"] == "p2"]
    assert all(p2[i]["tracked"] == "0" and p2[i]["source"] == "none" for i in range(10, 15))
    assert all(r["source"] != "none" for r in rows if r["person"] == "p1")
    for f in ("session.json", "looks.png", "attention.png", "session_grid.mp4", "participants/p1/timeline.json"):
        assert (out / f).is_file(), f
    assert m["video_grid_frames"] == 40 and 0.0 <= m["vfoa_accuracy"] <= 1.0


@pytest.fixture(scope="module")
def embedded_session(tmp_path_factory):
    out = tmp_path_factory.mktemp("session") / "run"
    return _analyze([f"input={EXAMPLE}", "analysis.progress=false"], out)


@pytest.mark.slow
def test_embedded_session_vfoa_against_truth(embedded_session):
    """The issue's must-show: ``python analyze.py input=examples/session`` (4 people, 20 s at 15 fps). Measured
    with the shipped gaze model 2026.12.4: 0.983 and 0.970 in two runs (head pose alone 0.953, majority 0.454);
    on the layout before the notes moved nearer (480 mm) 0.956 (seed 1 of the session 0.929), 0.968 with
    2026.12.3 (docs/analysis.md, 'Measured on the embedded session')."""
    m = embedded_session
    for p in ("p1", "p2", "p3", "p4"):
        assert f"vfoa_accuracy/{p}" in m and f"vfoa_head_accuracy/{p}" in m and f"nod_event_f1/{p}" in m
    assert m["vfoa_accuracy"] >= 0.85, m
    assert m["vfoa_accuracy"] > m["vfoa_majority_baseline_accuracy"] + 0.2


@pytest.mark.slow
def test_embedded_session_mutual_gaze_against_truth(embedded_session):
    """The issue's bound, kept strict: measured 1.0 (10 of 10 events; head pose alone 1.0) with the shipped gaze
    model 2026.12.4 (both layouts) and with 2026.12.3 (seed 1 of the session, not this test: 0.963, 12 detected of 14), 0.952
    with 2026.12.2, 0.737 with clgm_synthetic.pt (docs/analysis.md, 'Measured on the embedded session')."""
    assert embedded_session["mutual_gaze_event_f1"] >= 0.8, embedded_session


def _long_biwi(folder: Path, n: int, shared_dir: Path) -> Path:
    """A BIWI-format sequence of ``n`` frames: the real fixture frame, linked ``n`` times."""
    from nodgaze.headpose.io.biwi import link_repeated_frame

    return link_repeated_frame(shared_dir / "fixtures" / "biwi" / "hpdb" / "01", folder / "01", n)


def _peak_rss_mb(tmp_path: Path, seq: Path, tag: str) -> tuple[float, dict]:
    out = tmp_path / tag
    r = subprocess.run(["/usr/bin/time", "-f", "RSS_KB %M", str(ROOT / ".venv" / "bin" / "python"), str(ROOT / "analyze.py"),
                        f"input={seq}", "analysis.progress=false", "analysis.video=false", f"hydra.run.dir={out}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=3000)
    assert r.returncode == 0, r.stderr[-2000:]
    kb = [ln for ln in r.stderr.splitlines() if ln.startswith("RSS_KB")][-1].split()[1]
    return int(kb) / 1024.0, json.loads((out / "metrics.json").read_text())


@pytest.mark.slow
def test_soak_long_recording_memory_is_bounded(tmp_path, shared_dir):
    """The soak test of a long generated recording: 4,500 frames against 450 of a BIWI-format sequence (the
    real fixture frame linked N times, tracked throughout; past the start-up allocations). The peak memory of
    analyze.py grows by less than 4 KB a frame (31 KB before the per-frame results were streamed, 3.2-7.7
    KB before the pose writer kept only unflushed rows, the landmarks were kept only for the video and the
    nod detection ran in 2-minute blocks), the whole recording is in the timeline, and one hour at 30 fps
    extrapolates below 1.5 GB (the issue's target). Two single runs differ by up to ~40 MB whatever their
    length (measured: 1,117 MB at 450 frames, 1,076 MB at 4,500), so the slope is known to ~10 KB a frame
    over this span; 4 KB is what the 1.5-GB hour allows. The same measurement:
    benchmarks/bench_analysis_memory.py (docs/analysis.md, "Memory on long recordings")."""
    if not Path("/usr/bin/time").exists():
        pytest.skip("/usr/bin/time (GNU time) is needed to read the peak RSS of a child process")
    small, m_small = _peak_rss_mb(tmp_path, _long_biwi(tmp_path / "s", 450, shared_dir), "small")
    big, m_big = _peak_rss_mb(tmp_path, _long_biwi(tmp_path / "b", 4500, shared_dir), "big")
    assert m_big["frames"] == 4500 and m_big["tracked_ratio"] > 0.99
    tl = json.loads((tmp_path / "big" / "timeline.json").read_text())
    assert len(tl["frames"]) == 4500 and tl["frames"][-1]["frame"] == 4499
    slope_kb = (big - small) * 1024.0 / 4050
    assert slope_kb < 4.0, (small, big, slope_kb)
    assert big + max(slope_kb, 0.0) * (108_000 - 4500) / 1024.0 < 1536.0, (small, big, slope_kb)


def test_merge_only_from_earlier_participant_runs(tmp_path):
    """``analysis.session.participants_dir``: the cluster route's merge step, no participant re-analysed."""
    s, parts, _ = _truth_session(tmp_path, 6.0)
    out = tmp_path / "run"
    m = _analyze([f"input={s.path.parent}", f"analysis.session.participants_dir={parts}", "analysis.progress=false"], out)
    assert not (out / "participants").exists()
    assert m["vfoa_accuracy"] > 0.9 and (out / "session.json").is_file() and (out / "looks.png").is_file()
    assert m["video_grid"] == "no participant video"
