"""What every atheris target shares: the harness of tests/fuzz/targets.py under coverage guidance.

An input is ``[target, mode, seed, file] + rest``: ``target`` picks one of the script's readers; with
``mode % 4 == 0`` the ``rest`` bytes are the whole content of the seed's ``file`` (libFuzzer mutates the
bytes itself, starting from the seed corpus that ``fuzz/run.py`` writes); otherwise ``rest`` drives the
structured mutations of tests/fuzz/mutators.py (truncation at boundaries, extreme numbers, ...). Every
input goes through :func:`targets.run_case` (the same property as the hypothesis tests); a failure
raises, atheris stops and writes the input under ``outputs/fuzz/crashes/`` (``-artifact_prefix``), and
``run_case`` saves the decoded files next to it.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT / "tests" / "fuzz", ROOT / "tests" / "data", ROOT / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

HEADER = 4


class BytesSource:
    """A :class:`mutators.Source` reading its choices from the fuzzer's bytes (zeros once they run out)."""

    def __init__(self, data: bytes):
        self.data, self.pos = data, 0

    def _take(self, n: int) -> bytes:
        out = self.data[self.pos:self.pos + n]
        self.pos += n
        return out + b"\0" * (n - len(out))

    def int(self, lo: int, hi: int) -> int:
        if hi <= lo:
            return lo
        span = hi - lo + 1
        nbytes = 1 if span <= 256 else 2 if span <= 65536 else 4
        return lo + int.from_bytes(self._take(nbytes), "little") % span

    def bytes(self, n: int) -> bytes:
        return self._take(n)


def decode(targets_mod, names: list[str], data: bytes):
    """Input bytes -> (target, case) (module docstring); None for the file-name pseudo-target."""
    head = data[:HEADER] + b"\0" * max(0, HEADER - len(data))
    name = names[head[0] % len(names)]
    if name == "columbiagaze_name":
        return name, data[HEADER:].decode("utf-8", errors="replace")
    t = targets_mod.TARGETS[name]
    rest = data[HEADER:]
    if head[1] % 4 == 0:
        seed = head[2] % len(t.seed_files)
        files = dict(t.seed_files[seed])
        fname = sorted(t.kinds)[head[3] % len(t.kinds)]
        files[fname] = rest
        return t, targets_mod.Case(name, seed, files, [(fname, "raw")])
    return t, targets_mod.make_case(t, BytesSource(rest))


def seed_corpus(targets_mod, names: list[str]) -> list[bytes]:
    """One raw-mode input per (target, seed, mutable file): the valid files themselves."""
    out = []
    for ti, name in enumerate(names):
        if name == "columbiagaze_name":
            out += [bytes([ti, 0, 0, 0]) + s.encode() for s in targets_mod.NAME_SEEDS]
            continue
        t = targets_mod.TARGETS[name]
        for si, files in enumerate(t.seed_files):
            for fi, fname in enumerate(sorted(t.kinds)):
                out.append(bytes([ti, 0, si, fi]) + files[fname])
        out.append(bytes([ti, 1, 0, 0]))  # a structured-mutation input
    return out


def main(names: list[str]) -> None:
    import atheris

    with atheris.instrument_imports(include=["nodgaze"]):
        import targets

        targets._warm()
    logging.disable(logging.WARNING)
    for n in names:  # build the seeds before fuzzing starts
        if n in targets.TARGETS:
            targets.TARGETS[n].seed_files

    def one_input(data: bytes) -> None:
        t, case = decode(targets, names, data)
        if t == "columbiagaze_name":
            targets.parse_name_property(case)
        else:
            targets.run_case(t, case, workdir=targets.OUT / "work")

    if "--write-seeds" in sys.argv:  # fuzz/run.py: python fuzz/fuzz_x.py --write-seeds <dir>
        d = Path(sys.argv[sys.argv.index("--write-seeds") + 1])
        d.mkdir(parents=True, exist_ok=True)
        for i, s in enumerate(seed_corpus(targets, names)):
            (d / f"seed_{i:03d}").write_bytes(s)
        return
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()
