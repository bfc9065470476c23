"""The widget's arrangement for the room the browser reports (fitting.py)."""

from __future__ import annotations

import qwidget as qw
from qwidget.widget.fitting import Arrangement, arrangement
from qwidget.widget.layout import GRID_TARGET, RIGHT_WIDTH


def test_unknown_room_keeps_the_default():
    assert arrangement(0, 0) == Arrangement()


def test_a_wide_screen_keeps_the_full_size_grid_beside_the_panels():
    plan = arrangement(1500, 1080)
    assert (plan.grid_target, plan.beside, plan.update_first, plan.narrow) == (
        GRID_TARGET, True, False, False
    )  # fmt: skip


def test_a_laptop_with_the_file_browser_open_shrinks_the_grid_to_keep_the_panels_beside():
    plan = arrangement(934, 768)  # measured: 1366x768 JupyterLab, file browser open
    assert plan.beside and plan.update_first and plan.narrow
    assert 300 <= plan.grid_target < GRID_TARGET
    assert 2 * 14 + plan.grid_target + 1 + 14 + RIGHT_WIDTH <= 934


def test_a_narrow_room_stacks_the_panels_and_nothing_is_wider_than_the_room():
    plan = arrangement(420, 768)
    assert not plan.beside
    assert plan.grid_target <= 420 - 28 and plan.panel_width <= 420 - 28


def test_the_widget_follows_the_room_it_is_given():
    w = qw.QLearningWidget(preset="Simple", seed=0)
    w._reach.width, w._reach.height = 934, 768
    size = w.painter.grid.cell_size
    assert size * 5 <= arrangement(934, 768).grid_target and size < 88
    assert w.panels.main.layout.flex_flow == "row wrap"
    assert w.panels.right.children[:3] == (w.panels.update, w.panels.choice, w.panels.stats)
    assert w.painter.cell_at(size * 4.5, size * 0.5) == (4, 0)  # clicks follow the new size
    w._reach.width = 600
    assert w.panels.main.layout.flex_flow == "column"
    w._reach.width, w._reach.height = 1600, 1080
    assert w.painter.grid.cell_size == 88
    assert w.panels.right.children[:3] == (w.panels.stats, w.panels.choice, w.panels.update)
    assert w.errors.text == ""
    w.close()


def test_a_cell_size_the_user_chose_is_kept():
    w = qw.QLearningWidget(preset="Simple", seed=0, cell_size=60)
    w._reach.width, w._reach.height = 700, 768
    assert w.painter.grid.cell_size == 60
    w.close()


def test_a_short_window_or_a_narrow_room_makes_the_controls_compact():
    assert arrangement(934, 768).compact and arrangement(600, 1080).compact
    assert not arrangement(1500, 1080).compact
    w = qw.QLearningWidget(preset="Simple", seed=0)
    w._reach.width, w._reach.height = 934, 768
    assert "qw-compact" in w._dom_classes
    w._reach.width, w._reach.height = 1600, 1080
    assert "qw-compact" not in w._dom_classes
