"""The widget's modules keep one job each: these fail if the split of app.py is undone."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

WIDGET = Path(__file__).resolve().parents[2] / "qwidget" / "widget"


def tree(module: str) -> ast.Module:
    return ast.parse((WIDGET / f"{module}.py").read_text(encoding="utf-8"))


def imported(module: str) -> set[str]:
    """The top-level packages and the sibling modules ``module`` imports."""
    found = set()
    for node in ast.walk(tree(module)):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                found.add(node.module.split(".")[0])
            elif node.level == 1:
                found.update([node.module] if node.module else [a.name for a in node.names])
    return found


def test_app_holds_the_widget_and_nothing_else():
    module = tree("app")
    classes = [node.name for node in module.body if isinstance(node, ast.ClassDef)]
    assert classes == ["QLearningWidget"]  # trait types live in traits.py
    assert not any(isinstance(node, ast.AsyncFunctionDef) for node in ast.walk(module))
    assert not {"asyncio", "threading", "traceback", "math", "numbers"} & imported("app")
    lines = (WIDGET / "app.py").read_text(encoding="utf-8").count("\n")
    # Six concerns are mixins of their own modules (dp, driving, looks, snapshot, authoring,
    # beyond_widget); what stays is the wiring: a new concern gets a module, not more lines.
    assert lines <= 600, f"app.py has {lines} lines: give the new concern a module of its own"


def test_the_run_loop_lives_in_running_and_knows_no_widget():
    assert not {"ipywidgets", "ipycanvas", "traitlets"} & imported("running")
    coroutines = [
        node.name
        for module in WIDGET.glob("*.py")
        for node in ast.walk(tree(module.stem))
        if isinstance(node, ast.AsyncFunctionDef)
    ]
    assert sorted(coroutines) == ["_run", "_sleep", "_train"]


@pytest.mark.parametrize(
    "module", ["scene", "views", "svg", "running", "parameters", "timeline", "beyond"]
)
def test_pure_modules_import_no_widget_library(module):
    assert not {"ipywidgets", "ipycanvas", "traitlets"} & imported(module)


def test_the_trait_types_validate_through_the_shared_checks():
    assert "validate" not in {
        alias.name
        for node in ast.walk(tree("app"))
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }  # no @validate methods on the widget: the trait types check their values
    assert " must be " not in (WIDGET / "app.py").read_text(encoding="utf-8")
    assert "from ..engine import checks" in (WIDGET / "traits.py").read_text(encoding="utf-8")
