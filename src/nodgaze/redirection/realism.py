"""The subjective realism test of redirected eyes (thesis §6.7.6, Fig. 6.7-6.8).

Each trial shows two eye images of one person at the same head pose (within ``max_head_diff_deg``,
2°) with the same gaze label: a real sample, and a redirected one (another sample of that person
redirected by ``dg = g_real - g_other``), at random sides. The participant clicks the one they think is
real; the choice and the decision time go to ``<run dir>/realism_responses.json``, the trials themselves
(both images, dg, head poses, sides) to ``realism_trials.npz``, so a session can be re-analysed.
:func:`report` analyses the 2AFC answers: the share of trials in which the redirected image was judged
real (0.5 = indistinguishable) with its 95% Wilson interval and a two-sided binomial test against 0.5,
the decision times (mean, median; correct vs wrong answers), and both against the redirection angle
``|dg|`` (``realism_report.png``, ``realism_analysis.json``).

The server (standard library ``http.server``) binds to 127.0.0.1 only, answers a fixed set of routes,
validates every request (trial numbers, sides, JSON body size and fields) and writes nothing but the
responses file in the run folder.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import ClassVar, Optional

import cv2
import numpy as np
import torch
from scipy.stats import binomtest

from nodgaze.core.constraints import Interval, NONNEG
from nodgaze.core.errors import ConfigError
from nodgaze.core.tensors import as_tensors
from nodgaze.core.training import instantiate
from nodgaze.redirection.tasks import pretrain_redirection

log = logging.getLogger(__name__)

SIDES = ("left", "right")
MAX_BODY = 1024

PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>Which eye is real?</title>
<style>body{font-family:sans-serif;text-align:center}img{width:360px;image-rendering:pixelated;margin:12px;
cursor:pointer;border:2px solid #ccc}#status{margin:12px}</style></head><body>
<h2>Which eye image is real? Click it.</h2><div id="status">loading</div>
<div><img id="left" alt="left"><img id="right" alt="right"></div>
<script>
let trial=null, shown=0;
async function next(){
  const r = await fetch('/trial'); const t = await r.json();
  if(t.done){document.getElementById('status').textContent='done, thank you';
    document.getElementById('left').remove(); document.getElementById('right').remove(); return;}
  trial=t.trial; let loaded=0;
  for(const s of ['left','right']){const im=document.getElementById(s);
    im.onload=()=>{loaded++; if(loaded==2){shown=performance.now();
      document.getElementById('status').textContent='trial '+(trial+1)+' of '+t.total;}};
    im.src='/img/'+trial+'/'+s+'.png';}
}
async function choose(side){
  if(trial===null||shown===0) return;
  const ms=performance.now()-shown; shown=0;
  await fetch('/answer',{method:'POST',headers:{'Content-Type':'application/json'},
    body:JSON.stringify({trial:trial,choice:side,time_ms:ms})});
  next();
}
document.getElementById('left').onclick=()=>choose('left');
document.getElementById('right').onclick=()=>choose('right');
next();
</script></body></html>"""


def make_trials(samples, net, num_trials: int, pitch_deg=(-10.0, 10.0), yaw_deg=(-15.0, 15.0), seed: int = 0,
                max_head_diff_deg: float = 2.0) -> list[dict]:
    """``num_trials`` pairs (real, redirected) of one subject at the same head pose and gaze label (Fig. 6.8).

    Candidates: every pair ``(i, j)`` of one subject whose head poses differ by at most
    ``max_head_diff_deg`` (norm of the pitch/yaw difference) and whose gaze difference ``dg = g_i - g_j``
    lies in the redirection ranges (and is at least 1°); ``num_trials`` of them at random, each unordered
    pair once. Sample ``j`` redirected by ``dg`` is the fake, sample ``i`` the real one. Each trial:
    ``real`` and ``fake`` uint8 images, ``dg_deg``, ``head_real_deg``, ``head_fake_deg``, ``head_diff_deg``,
    ``real_side`` (random), ``subject``, ``real_index`` / ``source_index`` (into ``samples``).
    """
    rng = np.random.default_rng(seed)
    lo = np.radians([pitch_deg[0], yaw_deg[0]])
    hi = np.radians([pitch_deg[1], yaw_deg[1]])
    cand = []
    for s in np.unique(samples.subject):
        idx = np.flatnonzero(samples.subject == s)
        if len(idx) < 2:
            continue
        i, j = np.meshgrid(idx, idx, indexing="ij")
        i, j = i.ravel(), j.ravel()
        keep = i < j  # each unordered pair once; its direction is drawn below
        i, j = i[keep], j[keep]
        close = np.degrees(np.linalg.norm(samples.head[i] - samples.head[j], axis=1)) <= float(max_head_diff_deg)
        i, j = i[close], j[close]
        flip = rng.integers(2, size=len(i)).astype(bool)
        i, j = np.where(flip, j, i), np.where(flip, i, j)
        dg = samples.gaze[i] - samples.gaze[j]
        ok = ((dg >= lo) & (dg <= hi)).all(1) & (np.abs(np.degrees(dg)).max(1) >= 1.0)
        cand += list(zip(i[ok].tolist(), j[ok].tolist()))
    if len(cand) < int(num_trials):
        raise ConfigError("realism.num_trials", f"found only {len(cand)} same-person pairs within "
                          f"{max_head_diff_deg}° of head pose and the redirection ranges, {num_trials} asked")
    pick = rng.choice(len(cand), size=int(num_trials), replace=False)
    trials = []
    net.eval()
    for k in pick:
        i, j = cand[int(k)]
        dg = (samples.gaze[i] - samples.gaze[j]).astype(np.float32)
        img, head, _ = as_tensors(samples.select([j]))
        with torch.no_grad():
            out, _ = net.redirect(img, torch.from_numpy(dg[None]), head)
        fake = (out[0, 0].clamp(0, 1).numpy() * 255).round().astype(np.uint8)
        trials.append({"real": samples.images[i], "fake": fake, "dg_deg": np.degrees(dg).tolist(),
                       "head_real_deg": np.degrees(samples.head[i]).tolist(),
                       "head_fake_deg": np.degrees(samples.head[j]).tolist(),
                       "head_diff_deg": float(np.degrees(np.linalg.norm(samples.head[i] - samples.head[j]))),
                       "real_side": SIDES[int(rng.integers(2))], "real_index": int(i), "source_index": int(j),
                       "subject": samples.subject_names[int(samples.subject[i])] if samples.subject_names
                       else str(int(samples.subject[i]))})
    return trials


def save_trials(path, trials: list[dict]) -> None:
    """The trials of a session (images, angles, sides, subjects) as one ``.npz``."""
    np.savez_compressed(path, real=np.stack([t["real"] for t in trials]), fake=np.stack([t["fake"] for t in trials]),
                        dg_deg=np.array([t["dg_deg"] for t in trials]),
                        head_real_deg=np.array([t.get("head_real_deg", [np.nan] * 2) for t in trials]),
                        head_fake_deg=np.array([t.get("head_fake_deg", [np.nan] * 2) for t in trials]),
                        real_side=np.array([t["real_side"] for t in trials]),
                        subject=np.array([str(t["subject"]) for t in trials]))


class RealismServer:
    """Serves the trials on ``http://127.0.0.1:<port>/`` and records the answers (module docstring)."""

    def __init__(self, run_dir, trials: list[dict], port: int = 0, scale: int = 6):
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / "realism_responses.json"
        self.trials = trials
        self.responses: list[dict] = []
        self.lock = threading.Lock()
        self.done = threading.Event()
        self.served_at: dict[int, float] = {}
        self.png = []
        for t in trials:
            enc = {}
            for key in ("real", "fake"):
                big = cv2.resize(t[key], None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
                enc[key] = cv2.imencode(".png", big)[1].tobytes()
            self.png.append(enc)
        save_trials(self.run_dir / "realism_trials.npz", trials)
        self.httpd = ThreadingHTTPServer(("127.0.0.1", int(port)), self._handler())
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/"
        self._write()

    # state ------------------------------------------------------------------
    def next_trial(self) -> int | None:
        k = len(self.responses)
        return k if k < len(self.trials) else None

    def image(self, k: int, side: str) -> bytes:
        t = self.trials[k]
        return self.png[k]["real" if side == t["real_side"] else "fake"]

    def answer(self, trial: int, choice: str, time_ms: float) -> dict:
        with self.lock:
            if trial != self.next_trial():
                raise ValueError(f"trial {trial} is not the pending one ({self.next_trial()})")
            t = self.trials[trial]
            served = self.served_at.get(trial)
            rec = {"trial": trial, "choice": choice, "real_side": t["real_side"], "correct": choice == t["real_side"],
                   "time_s": float(time_ms) / 1000.0,
                   "server_time_s": None if served is None else time.monotonic() - served,
                   "dg_pitch_deg": t["dg_deg"][0], "dg_yaw_deg": t["dg_deg"][1], "subject": t["subject"],
                   "head_diff_deg": t.get("head_diff_deg")}
            self.responses.append(rec)
            self._write()
            if self.next_trial() is None:
                self.done.set()
            return rec

    def _write(self) -> None:
        tmp = self.path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps({"num_trials": len(self.trials), "responses": self.responses}, indent=1))
        tmp.replace(self.path)

    # http ---------------------------------------------------------------------
    def _handler(self):
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, fmt, *args):  # quiet; the responses file is the record
                log.debug(fmt, *args)

            def _send(self, code: int, body: bytes, ctype: str) -> None:
                self.send_response(code)
                self.send_header("Content-Type", ctype)
                self.send_header("Content-Length", str(len(body)))
                self.send_header("Cache-Control", "no-store")
                self.end_headers()
                self.wfile.write(body)

            def _json(self, code: int, obj) -> None:
                self._send(code, json.dumps(obj).encode(), "application/json")

            def do_GET(self):  # noqa: N802 (http.server API)
                path = self.path.split("?", 1)[0]
                if path in ("/", "/index.html"):
                    return self._send(200, PAGE.encode(), "text/html; charset=utf-8")
                if path == "/trial":
                    k = server.next_trial()
                    if k is None:
                        return self._json(200, {"done": True})
                    server.served_at.setdefault(k, time.monotonic())
                    return self._json(200, {"trial": k, "total": len(server.trials)})
                parts = path.split("/")
                if len(parts) == 4 and parts[1] == "img" and parts[2].isdigit() and parts[3] in ("left.png", "right.png"):
                    k = int(parts[2])
                    if k < len(server.trials):
                        return self._send(200, server.image(k, parts[3][:-4]), "image/png")
                return self._json(404, {"error": "not found"})

            def do_POST(self):  # noqa: N802
                if self.path != "/answer":
                    return self._json(404, {"error": "not found"})
                try:
                    n = int(self.headers.get("Content-Length", "-1"))
                except ValueError:
                    n = -1
                if not 0 < n <= MAX_BODY:
                    return self._json(400, {"error": f"body must be 1..{MAX_BODY} bytes"})
                try:
                    body = json.loads(self.rfile.read(n))
                    trial, choice, ms = body["trial"], body["choice"], body["time_ms"]
                    if not isinstance(trial, int) or isinstance(trial, bool) or choice not in SIDES:
                        raise ValueError("trial must be an integer and choice left or right")
                    if not isinstance(ms, (int, float)) or not 0 <= float(ms) <= 3.6e6:
                        raise ValueError("time_ms must be a number of milliseconds in [0, 3.6e6]")
                    rec = server.answer(trial, choice, float(ms))
                except (ValueError, KeyError, TypeError, json.JSONDecodeError) as e:
                    return self._json(400, {"error": str(e)})
                return self._json(200, {"ok": True, "correct": rec["correct"]})

        return Handler

    def serve(self, timeout_s: float | None = None, linger_s: float = 3.0) -> bool:
        """Serve until every trial is answered or ``timeout_s`` passes; True when complete.

        After the last answer the page is served ``linger_s`` more seconds (its "done" message).
        """
        thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        thread.start()
        try:
            complete = self.done.wait(timeout_s)
            if complete:
                time.sleep(linger_s)
            return complete
        finally:
            self.httpd.shutdown()
            self.httpd.server_close()


def _wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return float(c - h), float(c + h)


def report(run_dir, bins_deg=(0, 5, 10, 15, 25)) -> dict:
    """The 2AFC analysis of a session (module docstring): metrics, ``realism_analysis.json`` and
    ``realism_report.png`` (share judged real and decision time against ``|dg|``)."""
    # in function: the Agg backend is chosen (matplotlib.use) before pyplot is imported
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    path = run_dir / "realism_responses.json"
    if not path.is_file():
        raise ConfigError("realism", f"no responses file {path}")
    data = json.loads(path.read_text())
    r = data["responses"]
    if not r:
        return {"realism_num_answers": 0}
    ang = np.array([np.hypot(x["dg_pitch_deg"], x["dg_yaw_deg"]) for x in r])
    correct = np.array([x["correct"] for x in r], dtype=float)
    tsec = np.array([x["time_s"] for x in r])
    n, fooled = len(r), int((correct == 0).sum())
    lo, hi = _wilson(fooled, n)
    edges = np.asarray(bins_deg, dtype=float)
    which = np.clip(np.digitize(ang, edges) - 1, 0, len(edges) - 2)
    bins = []
    for b in range(len(edges) - 1):
        m = which == b
        if m.any():
            bins.append({"dg_low_deg": float(edges[b]), "dg_high_deg": float(edges[b + 1]), "num": int(m.sum()),
                         "share_fake_judged_real": float(1 - correct[m].mean()),
                         "mean_time_s": float(tsec[m].mean())})
    out = {"realism_num_answers": n, "realism_accuracy": float(correct.mean()),
           "realism_share_fake_judged_real": fooled / n, "realism_share_fake_judged_real_ci95_low": lo,
           "realism_share_fake_judged_real_ci95_high": hi,
           "realism_binomial_p_vs_chance": float(binomtest(fooled, n, 0.5).pvalue),
           "realism_mean_time_s": float(tsec.mean()), "realism_median_time_s": float(np.median(tsec)),
           "realism_mean_time_correct_s": float(tsec[correct == 1].mean()) if (correct == 1).any() else float("nan"),
           "realism_mean_time_wrong_s": float(tsec[correct == 0].mean()) if (correct == 0).any() else float("nan")}
    (run_dir / "realism_analysis.json").write_text(json.dumps({**out, "bins": bins}, indent=1))
    fig, axes = plt.subplots(1, 2, figsize=(8, 3))
    centers = [0.5 * (b["dg_low_deg"] + b["dg_high_deg"]) for b in bins]
    axes[0].plot(centers, [b["share_fake_judged_real"] for b in bins], "o-")
    axes[0].set_ylim(0, 1)
    axes[0].axhline(0.5, color="gray", ls=":")
    axes[0].set_xlabel("|dg| (deg)")
    axes[0].set_ylabel("redirected judged real")
    axes[1].plot(centers, [b["mean_time_s"] for b in bins], "o-")
    axes[1].set_xlabel("|dg| (deg)")
    axes[1].set_ylabel("decision time (s)")
    fig.tight_layout()
    fig.savefig(run_dir / "realism_report.png", dpi=120)
    plt.close(fig)
    return out


@dataclass
class RealismConfig:
    """The ``realism`` section of ``experiment=realism_test`` (thesis §6.7.6), registered as
    ``realism/realism_schema``; the experiment's YAML documents the keys."""

    net: Optional[str] = None  # a state dict written by a redftadap_* / redirection_da_* run; null: pre-train first
    num_trials: int = 50  # the thesis: 50 pairs per participant
    max_head_diff_deg: float = 2.0  # a trial's real and redirected images are at the same head pose within this
    port: int = 0  # 0: a free port (the URL is printed and written to D/server.json)
    timeout_s: Optional[float] = 3600.0  # stop serving after this long (null: until every trial is answered)

    _parameter_constraints: ClassVar[dict] = {"num_trials": Interval(1, 100_000, integer=True), "max_head_diff_deg": Interval(0, 180),
                                              "port": Interval(0, 65535, integer=True), "timeout_s": NONNEG}


def run_realism_test(cfg, writer) -> dict:
    """Task ``realism_test``: pairs from the test subjects of ``cfg.data``, the server, then the report."""
    rc = cfg.realism
    dm = instantiate(cfg.data, "data")
    dm.setup("test")
    net = instantiate(cfg.redirection.net, "redirection.net")
    if rc.net:
        p = Path(rc.net)
        if not p.is_file():
            raise ConfigError("realism.net", f"no such file: {p} (a run's redirection_da_net.pt)")
        net.load_state_dict(torch.load(p, map_location="cpu", weights_only=True))
    else:
        log.info("realism.net not given: pre-training the redirection net on synthetic pairs first")
        net, _, _ = pretrain_redirection(cfg, writer)
    trials = make_trials(dm.splits["test"], net, rc.num_trials, cfg.adaptation.dg.pitch_deg, cfg.adaptation.dg.yaw_deg,
                         seed=int(cfg.seed or 0), max_head_diff_deg=float(rc.max_head_diff_deg))
    server = RealismServer(writer.run_dir, trials, port=int(rc.port))
    (Path(writer.run_dir) / "server.json").write_text(json.dumps({"url": server.url}))
    log.info("realism test: open %s (%d trials)", server.url, len(trials))
    print(f"realism test: open {server.url} in a browser ({len(trials)} trials)", flush=True)
    complete = server.serve(float(rc.timeout_s) if rc.timeout_s else None)
    out = report(writer.run_dir)
    out["realism_complete"] = int(bool(complete))
    return out


if __name__ == "__main__":
    import sys

    print(json.dumps(report(sys.argv[1]), indent=2))
