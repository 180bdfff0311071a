"""Realism test (thesis §6.7.6): the pairs, request validation, the responses file, a real headless browser."""

import json
import shutil
import threading
import urllib.error
import urllib.request

import numpy as np
import pytest

from nodgaze.core.samples import GazeSamples
from nodgaze.redirection.net import RedirectionNet
from nodgaze.redirection.realism import RealismServer, make_trials, report


@pytest.fixture
def trials():
    rng = np.random.default_rng(0)
    n = 40
    head = np.radians(rng.uniform(-20, 20, (n, 2)))
    head[1::2] = head[::2] + np.radians(rng.uniform(-1.0, 1.0, (n // 2, 2)))  # 20 close pairs, the rest far apart
    s = GazeSamples(images=rng.integers(0, 255, (n, 36, 60), dtype=np.uint8), gaze=rng.uniform(-0.1, 0.1, (n, 2)),
                    head=head, subject=np.repeat([0, 1], n // 2))
    net = RedirectionNet(channels=4, cond_features=4)  # identity field: the "fake" is the other sample itself
    out = make_trials(s, net, 6, seed=1)
    for t in out:  # same person, same head pose within 2°, same label: dg within the ranges
        assert abs(t["dg_deg"][0]) <= 10 and abs(t["dg_deg"][1]) <= 15
        assert t["head_diff_deg"] <= 2.0 and s.subject[t["real_index"]] == s.subject[t["source_index"]]
        np.testing.assert_allclose(t["dg_deg"], np.degrees(s.gaze[t["real_index"]] - s.gaze[t["source_index"]]),
                                   atol=1e-4)
        np.testing.assert_array_equal(t["fake"], s.images[t["source_index"]])
    assert len({frozenset((t["real_index"], t["source_index"])) for t in out}) == 6
    far = np.linalg.norm(head[:, None] - head[None], axis=2)
    assert (np.degrees(far[np.triu_indices(n, 1)]) > 2).mean() > 0.9  # most pairs are not candidates
    with pytest.raises(Exception, match="realism.num_trials"):
        make_trials(s, net, 30, seed=1)  # only 20 close pairs exist
    return out


def _get(url):
    with urllib.request.urlopen(url, timeout=10) as r:
        return r.status, r.read()


def _post(url, body: bytes):
    req = urllib.request.Request(url, data=body, headers={"Content-Type": "application/json"}, method="POST")
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def _serve(server):
    th = threading.Thread(target=server.serve, kwargs={"timeout_s": 120}, daemon=True)
    th.start()
    return th


def test_server_validates_requests_and_records_answers(tmp_path, trials):
    server = RealismServer(tmp_path, trials)
    assert server.url.startswith("http://127.0.0.1:")
    th = _serve(server)
    u = server.url
    assert _get(u + "trial")[1] == b'{"trial": 0, "total": 6}'
    status, png = _get(u + "img/0/left.png")
    assert status == 200 and png[:4] == b"\x89PNG"
    for bad in ("img/99/left.png", "img/0/up.png", "img/../../etc/passwd", "metrics.json", "realism_responses.json"):
        with pytest.raises(urllib.error.HTTPError) as e:
            _get(u + bad)
        assert e.value.code == 404
    for body in (b"not json", b'{"trial": 0, "choice": "up", "time_ms": 5}', b'{"trial": 3, "choice": "left", "time_ms": 5}',
                 b'{"trial": 0, "choice": "left", "time_ms": -1}', b'{"trial": true, "choice": "left", "time_ms": 1}',
                 b"x" * 5000):
        assert _post(u + "answer", body)[0] == 400
    for k, t in enumerate(trials):
        choice = t["real_side"] if k % 2 == 0 else ("left" if t["real_side"] == "right" else "right")
        status, ans = _post(u + "answer", json.dumps({"trial": k, "choice": choice, "time_ms": 1000.0 * (k + 1)}).encode())
        assert status == 200 and ans["correct"] == (k % 2 == 0)
    th.join(10)
    assert server.done.is_set()
    data = json.loads((tmp_path / "realism_responses.json").read_text())
    assert len(data["responses"]) == 6 and [r["trial"] for r in data["responses"]] == list(range(6))
    m = report(tmp_path)
    assert m["realism_accuracy"] == pytest.approx(0.5) and m["realism_mean_time_s"] == pytest.approx(3.5)
    assert m["realism_share_fake_judged_real"] == pytest.approx(0.5)
    assert m["realism_share_fake_judged_real_ci95_low"] < 0.5 < m["realism_share_fake_judged_real_ci95_high"]
    assert m["realism_binomial_p_vs_chance"] == pytest.approx(1.0)
    # answers 1, 3, 5 were right (times 1, 3, 5 s), 2, 4, 6 wrong
    assert m["realism_mean_time_correct_s"] == pytest.approx(3.0) and m["realism_mean_time_wrong_s"] == pytest.approx(4.0)
    assert (tmp_path / "realism_report.png").stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["realism_analysis.json", "realism_report.png",
                                                          "realism_responses.json", "realism_trials.npz"]
    saved = np.load(tmp_path / "realism_trials.npz")
    np.testing.assert_array_equal(saved["fake"], np.stack([t["fake"] for t in trials]))
    assert list(saved["real_side"]) == [t["real_side"] for t in trials]


def test_report_of_a_session_where_redirected_eyes_are_always_spotted(tmp_path):
    resp = [{"trial": k, "choice": "left", "real_side": "left", "correct": True, "time_s": 1.0 + k % 3,
             "dg_pitch_deg": 3.0, "dg_yaw_deg": 4.0 * (k % 4), "subject": "s00"} for k in range(40)]
    (tmp_path / "realism_responses.json").write_text(json.dumps({"num_trials": 40, "responses": resp}))
    m = report(tmp_path)
    assert m["realism_share_fake_judged_real"] == 0.0 and m["realism_share_fake_judged_real_ci95_high"] < 0.1
    assert m["realism_binomial_p_vs_chance"] < 1e-9
    bins = json.loads((tmp_path / "realism_analysis.json").read_text())["bins"]
    assert sum(b["num"] for b in bins) == 40 and {b["dg_low_deg"] for b in bins} == {0.0, 5.0, 10.0}


@pytest.mark.skipif(shutil.which("chromedriver") is None, reason="chromium-driver not installed (scripts/install.sh installs it)")
def test_a_headless_browser_does_three_trials(tmp_path, trials):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait

    trials = trials[:3]
    server = RealismServer(tmp_path, trials)
    th = _serve(server)
    opts = webdriver.ChromeOptions()
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu"):
        opts.add_argument(a)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
    try:
        driver.get(server.url)
        wait = WebDriverWait(driver, 30)
        for k in range(3):
            wait.until(EC.text_to_be_present_in_element((By.ID, "status"), f"trial {k + 1} of 3"))
            driver.find_element(By.ID, trials[k]["real_side"] if k < 2 else "left").click()
        wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "done"))
    except Exception:
        print("status:", driver.find_element(By.ID, "status").text, driver.get_log("browser"))
        raise
    finally:
        driver.quit()
    th.join(10)
    r = json.loads((tmp_path / "realism_responses.json").read_text())["responses"]
    assert [x["trial"] for x in r] == [0, 1, 2]
    assert r[0]["correct"] and r[1]["correct"] and r[2]["correct"] == (trials[2]["real_side"] == "left")
    assert all(0 < x["time_s"] < 30 for x in r)
