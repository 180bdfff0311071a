"""atheris target: the config checks (nodgaze.core.config) under override values the fuzzer writes.

An input is ``[experiment, leaf (2 bytes), mode] + text``: the experiment of tests/fuzz/test_fuzz_configs.py's
sample, one leaf key of its composed config, and ``text`` parsed by Hydra's override parser as the value of
``key=text`` (``mode % 5 == 0``: ``+<parent>.<name from text>=1``, a new key). The property is the one of
tests/fuzz/test_fuzz_configs.py: the config validates or a ConfigError names the key, within 1 s of CPU
time. Text Hydra cannot parse as an override is left out (``compose`` reports it naming the override;
tested there). Run with ``make fuzz`` (``ARGS="--targets configs"``); ``--check-seeds`` runs the seed
corpus through the property without atheris.
"""

from __future__ import annotations

import logging
import re
import sys

from common import ROOT  # noqa: F401 — puts tests/fuzz and src on sys.path

HEADER = 4


def _setup():
    import os

    os.environ.setdefault("PROJECT_ROOT", str(ROOT))
    import test_fuzz_configs as t

    for name in t.EXPERIMENTS:
        t._leaves(name)
    return t


def one_input(t, data: bytes) -> None:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    head = data[:HEADER] + b"\0" * max(0, HEADER - len(data))
    names = sorted(t.EXPERIMENTS)
    name = names[head[0] % len(names)]
    leaves = t._leaves(name)
    key = leaves[int.from_bytes(head[1:3], "little") % len(leaves)][0]
    text = data[HEADER:].decode("utf-8", errors="replace")[:400]
    add = head[3] % 5 == 0
    if add:
        parent = key.rsplit(".", 1)[0] if "." in key else ""
        new = re.sub(r"[^A-Za-z0-9_]", "", text)[:20] or "zz"
        key, text = (f"{parent}.{new}" if parent else new), "1"
    try:
        ov = OverridesParser.create().parse_overrides([f"{'+' if add else ''}{key}={text}"])[0]
        if ov.is_sweep_override():
            return
        value = ov.value()
    except Exception:  # noqa: BLE001 — not an override Hydra would accept: compose names it (tested there)
        return

    t._check(key, lambda: t.mutate_and_validate(name, key, value, add))


def seed_corpus(t) -> list[bytes]:
    out = []  # small: the instrumented checks run a few inputs a second, and libFuzzer reads all seeds first
    texts = (b"abc", b"nan", b"-1", b"1e12", b"[1,2]", b"null")
    for ei, name in enumerate(sorted(t.EXPERIMENTS)):
        n = len(t._leaves(name))
        for j, li in enumerate(range(0, n, max(1, n // 3))):
            out.append(bytes([ei, li & 255, li >> 8, 1]) + texts[(ei + j) % len(texts)])
        out.append(bytes([ei, 7, 0, 0]) + b"hiden")
    return out


def main() -> None:
    if "--check-seeds" in sys.argv or "--write-seeds" in sys.argv:
        t = _setup()
        logging.disable(logging.WARNING)
        seeds = seed_corpus(t)
        if "--write-seeds" in sys.argv:  # fuzz/run.py: python fuzz/fuzz_configs.py --write-seeds <dir>
            from pathlib import Path

            d = Path(sys.argv[sys.argv.index("--write-seeds") + 1])
            d.mkdir(parents=True, exist_ok=True)
            for i, s in enumerate(seeds):
                (d / f"seed_{i:03d}").write_bytes(s)
        else:
            for s in seeds:
                one_input(t, s)
            print(f"{len(seeds)} seeds: the property holds")
        return
    import atheris

    with atheris.instrument_imports(include=["nodgaze"]):
        t = _setup()
    logging.disable(logging.WARNING)
    atheris.Setup(sys.argv, lambda data: one_input(t, data))
    atheris.Fuzz()


if __name__ == "__main__":
    main()
