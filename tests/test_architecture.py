"""The house has floors: the import-linter contract of pyproject.toml holds (docs/ARCHITECTURE.md), and no
module imports itself through a circle of others (in-function imports included)."""

from __future__ import annotations

from pathlib import Path

import grimp
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]


def test_the_import_contract_is_kept():
    """Layers + forbidden imports (pyproject.toml [tool.importlinter]); `make test` runs the same check."""
    assert lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True) == 0


def test_no_module_reaches_itself_through_other_modules():
    graph = grimp.build_graph("nodgaze", cache_dir=None)
    circles = []
    for m in sorted(graph.modules):
        for n in graph.find_modules_directly_imported_by(m):
            if n != m and graph.chain_exists(importer=n, imported=m):
                circles.append((m, n))
    assert not circles, circles[:5]
