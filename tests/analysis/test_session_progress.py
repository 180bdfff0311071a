"""A session's progress: one bar per participant, fed by the participants' progress files."""

import json
import time

from nodgaze.analysis.session import PROGRESS_FILE, _with_progress_bars
from nodgaze.analysis.tasks import _Progress


def test_participant_progress_files_feed_one_bar_each(tmp_path, capsys):
    files = [(f"p{k}", tmp_path / f"p{k}" / PROGRESS_FILE) for k in (1, 2)]
    for _, f in files:
        f.parent.mkdir()

    def run():  # two "participants" writing their progress as the frame loop does
        bars = [_Progress(50, name, True, log_every=10, progress_file=f) for name, f in files]
        for i in range(50):
            for b in bars:
                b(i, None, None)
            time.sleep(0.004)
        return ["done"]

    assert _with_progress_bars(run, files, poll_s=0.05) == ["done"]
    for _, f in files:
        assert json.loads(f.read_text())["done"] == 50
    out = capsys.readouterr().out
    assert "analyse p1" in out and "analyse p2" in out and "50/50" in out
