"""Make the format writers importable as ``writers`` from the data tests."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
