"""The targets of the benchmarks as data: each ``bench_*.py`` writes ``checks`` into its JSON, a list of
``{"name", "measured", "op", "target", "unit", "passed"}``; ``benchmarks/run.py`` re-evaluates them
(with any ``--target NAME=VALUE`` override), prints one summary table and exits non-zero naming every
failed check. A check is a comparison of one measured number with one target, ``op`` one of ``>=``,
``<=``, ``<``, ``>``; ratios against a reference measured in the same run (e.g. ours / Open3D) are
checks on the ratio, so the target stays a number.
"""

from __future__ import annotations

import math
import operator

OPS = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt}


def check(name: str, measured, op: str, target: float, unit: str = "") -> dict:
    if op not in OPS:
        raise ValueError(f"check {name}: op {op!r} not in {sorted(OPS)}")
    m = float(measured) if measured is not None else float("nan")
    return {"name": name, "measured": m, "op": op, "target": float(target), "unit": unit,
            "passed": bool(math.isfinite(m) and OPS[op](m, float(target)))}


def evaluate(c: dict, target: float | None = None) -> dict:
    t = c["target"] if target is None else float(target)
    m = c.get("measured")
    ok = m is not None and math.isfinite(float(m)) and OPS[c["op"]](float(m), t)
    return {**c, "target": t, "passed": bool(ok)}
