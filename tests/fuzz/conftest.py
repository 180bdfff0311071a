"""The fuzz harness (targets.py, mutators.py) and the format writers (tests/data/writers.py) importable."""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
for p in (HERE, HERE.parent / "data"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))
