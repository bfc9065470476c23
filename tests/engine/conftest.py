"""Shared worlds for the engine tests."""

from __future__ import annotations

import pytest

import qwidget as qw


@pytest.fixture
def simple() -> qw.GridWorld:
    """The 5×5 open field, start (0, 0), goal (4, 4)."""
    return qw.presets.load("Simple")


@pytest.fixture
def corridor() -> qw.GridWorld:
    """One row: start, empty, goal."""
    return qw.GridWorld.from_text("S.G")
