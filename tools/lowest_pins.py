"""Print the package's dependencies pinned to their lower bounds, for the oldest-versions job.

    .venv/bin/python tools/lowest_pins.py        # numpy==1.24 ipywidgets==8.0 ipycanvas==0.14

pyproject.toml is the one place the bounds are written; ``make test-oldest`` installs exactly
these versions (``==8.0`` matches 8.0.0) so the lowest versions the package claims are tested.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]


def lowest_pins(pyproject: Path = ROOT / "pyproject.toml") -> list[str]:
    """``name==lower bound`` for every dependency of ``[project]``.

    Raises
    ------
    ValueError
        For a dependency without a ``>=`` lower bound: it would be tested at its newest.
    """
    project = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]
    pins = []
    for requirement in project["dependencies"]:
        match = re.fullmatch(r"\s*([A-Za-z0-9_.-]+)\s*>=\s*([0-9][0-9.]*)\s*(,.*)?", requirement)
        if match is None:
            raise ValueError(f"dependency {requirement!r} has no '>=' lower bound to test")
        pins.append(f"{match.group(1)}=={match.group(2)}")
    return pins


if __name__ == "__main__":
    sys.stdout.write(" ".join(lowest_pins()) + "\n")
