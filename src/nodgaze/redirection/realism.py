"""The subjective realism test of redirected eyes (thesis §6.7.6, Fig. 6.7-6.8).

Each trial shows two eye images of one person with the same gaze label: a real sample, and a
redirected one (another sample of that person redirected by ``dg = g_real - g_other``), at random
sides. The participant clicks the one they think is real; the choice and the decision time go to
``<run dir>/realism_responses.json``. :func:`report` plots accuracy and decision time against the
redirection angle ``|dg|`` (``realism_report.png``).

The server (standard library ``http.server``) binds to 127.0.0.1 only, answers a fixed set of routes,
validates every request (trial numbers, sides, JSON body size and fields) and writes nothing but the
responses file in the run folder.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

from nodgaze.core.errors import ConfigError
from nodgaze.core.constraints import reads
from nodgaze.redirection.tasks import REDIRECTION_CONSTRAINTS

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


def make_trials(samples, net, num_trials: int, pitch_deg=(-10.0, 10.0), yaw_deg=(-15.0, 15.0), seed: int = 0) -> list[dict]:
    """``num_trials`` pairs (real, redirected) of one subject with the same gaze label (Fig. 6.8).

    Each trial: ``real`` and ``fake`` uint8 images, ``dg_deg`` (pitch, yaw) the redirection applied,
    ``real_side`` (random), ``subject``.
    """
    import torch

    from nodgaze.core.tensors import as_tensors

    rng = np.random.default_rng(seed)
    trials = []
    subjects = [s for s in np.unique(samples.subject) if (samples.subject == s).sum() >= 2]
    if not subjects:
        raise ConfigError("realism.num_trials", "needs a test subject with two or more samples")
    lo = np.radians([pitch_deg[0], yaw_deg[0]])
    hi = np.radians([pitch_deg[1], yaw_deg[1]])
    tries = 0
    while len(trials) < int(num_trials) and tries < 100 * int(num_trials):
        tries += 1
        s = subjects[int(rng.integers(len(subjects)))]
        idx = np.flatnonzero(samples.subject == s)
        i, j = rng.choice(idx, size=2, replace=False)
        dg = samples.gaze[i] - samples.gaze[j]
        if not ((dg >= lo) & (dg <= hi)).all() or np.abs(np.degrees(dg)).max() < 1.0:
            continue
        img, head, _ = as_tensors(samples.select([j]))
        with torch.no_grad():
            net.eval()
            out, _ = net.redirect(img, torch.from_numpy(dg[None].astype(np.float32)), head)
        fake = (out[0, 0].clamp(0, 1).numpy() * 255).round().astype(np.uint8)
        trials.append({"real": samples.images[i], "fake": fake, "dg_deg": np.degrees(dg).tolist(),
                       "real_side": SIDES[int(rng.integers(2))], "subject": samples.subject_names[int(s)]})
    if len(trials) < int(num_trials):
        raise ConfigError("realism.num_trials", f"found only {len(trials)} pairs within the redirection ranges")
    return trials


class RealismServer:
    """Serves the trials on ``http://127.0.0.1:<port>/`` and records the answers (module docstring)."""

    def __init__(self, run_dir, trials: list[dict], port: int = 0, scale: int = 6):
        import cv2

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
                   "dg_pitch_deg": t["dg_deg"][0], "dg_yaw_deg": t["dg_deg"][1], "subject": t["subject"]}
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


def report(run_dir, bins_deg=(0, 5, 10, 15, 25)) -> dict:
    """Accuracy and mean decision time against ``|dg|`` (degrees): ``realism_report.png`` + metrics."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    data = json.loads((run_dir / "realism_responses.json").read_text())
    r = data["responses"]
    if not r:
        return {"realism_num_answers": 0}
    ang = np.array([np.hypot(x["dg_pitch_deg"], x["dg_yaw_deg"]) for x in r])
    correct = np.array([x["correct"] for x in r], dtype=float)
    tsec = np.array([x["time_s"] for x in r])
    edges = np.asarray(bins_deg, dtype=float)
    which = np.clip(np.digitize(ang, edges) - 1, 0, len(edges) - 2)
    centers, acc, tm = [], [], []
    for b in range(len(edges) - 1):
        m = which == b
        if m.any():
            centers.append(0.5 * (edges[b] + edges[b + 1]))
            acc.append(correct[m].mean())
            tm.append(tsec[m].mean())
    fig, axes = plt.subplots(1, 2, figsize=(8, 3))
    axes[0].plot(centers, acc, "o-")
    axes[0].set_ylim(0, 1)
    axes[0].axhline(0.5, color="gray", ls=":")
    axes[0].set_xlabel("|dg| (deg)")
    axes[0].set_ylabel("accuracy (real picked)")
    axes[1].plot(centers, tm, "o-")
    axes[1].set_xlabel("|dg| (deg)")
    axes[1].set_ylabel("decision time (s)")
    fig.tight_layout()
    fig.savefig(run_dir / "realism_report.png", dpi=120)
    plt.close(fig)
    return {"realism_num_answers": len(r), "realism_accuracy": float(correct.mean()),
            "realism_mean_time_s": float(tsec.mean())}


@reads(redirection=REDIRECTION_CONSTRAINTS)
def run_realism_test(cfg, writer) -> dict:
    """Task ``realism_test``: pairs from the test subjects of ``cfg.data``, the server, then the report."""
    import torch

    from nodgaze.core.training import instantiate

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
        from nodgaze.redirection.tasks import pretrain_redirection

        log.info("realism.net not given: pre-training the redirection net on synthetic pairs first")
        net, _, _ = pretrain_redirection(cfg, writer)
    trials = make_trials(dm.splits["test"], net, rc.num_trials, cfg.adaptation.dg.pitch_deg, cfg.adaptation.dg.yaw_deg,
                         seed=int(cfg.seed or 0))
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
