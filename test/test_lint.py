"""Lint, as ROS packages carry beside their functional tests: pyflakes finds no unused
imports, undefined names or shadowed definitions anywhere in the package or the tests."""
from __future__ import annotations

from pathlib import Path

from pyflakes.api import checkRecursive
from pyflakes.reporter import Reporter

ROOT = Path(__file__).resolve().parent.parent


class _Collect:
    def __init__(self):
        self.lines = []

    def write(self, text):
        self.lines.append(text)


def test_pyflakes_clean():
    out, err = _Collect(), _Collect()
    paths = [str(ROOT / p) for p in ("gnc_nodes", "test", "bench", "scripts", "setup.py")]
    count = checkRecursive(paths, Reporter(out, err))
    assert count == 0, "".join(out.lines + err.lines)
