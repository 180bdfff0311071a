"""Every single-run command written in an experiment file's header composes and passes the config check
(a documented command that fails at start is a bug: `nod_test` on `test_mix` once did)."""

from __future__ import annotations

import re
import shlex

import pytest

from nodgaze.configs import compose
from nodgaze.core.config import conf_dir

_CMD = re.compile(r"python (train|evaluate|analyze)\.py (.*?)(?=\s+—|\s+-\s|\s+\(|\s*&&|\s*;|\s*$)")


def _documented() -> list[tuple[str, str, list[str]]]:
    out = []
    for f in sorted((conf_dir() / "experiment").glob("*.yaml")):
        for line in f.read_text().splitlines():
            if not line.startswith("#"):
                continue
            for m in _CMD.finditer(line):
                args = m.group(2).strip()
                if "<" in args or "..." in args:
                    continue  # a placeholder the user fills in
                toks = shlex.split(args)
                if "-m" in toks or "--multirun" in toks:
                    continue  # a sweep: its values are lists of runs
                out.append((f.name, m.group(1), [t for t in toks if not t.startswith("hydra.")]))
    return out


COMMANDS = _documented()


def test_the_headers_document_commands():
    assert len(COMMANDS) >= 25 and any(c[0] == "nod_test.yaml" for c in COMMANDS)


@pytest.mark.parametrize("name,entry,overrides", COMMANDS, ids=[f"{c[0]}:{' '.join(c[2])}"[:90] for c in COMMANDS])
def test_documented_command_composes_and_validates(name, entry, overrides):
    compose(entry, overrides)  # raises ConfigError naming the key
