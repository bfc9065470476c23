"""The widget's answers to the keys the browser sends (reach.js), without a browser."""

from __future__ import annotations

import ipywidgets
import pytest

import qwidget as qw
from qwidget.widget.reach import NAMES, TOOLTIPS
from qwidget.widget.running import IDLE, TRAINING


@pytest.fixture
def w():
    widget = qw.QLearningWidget(preset="Simple", seed=0)
    yield widget
    widget.close()


def press(widget, key):
    widget._reach._handle_custom_msg({"key": key}, [])
    assert widget.errors.text == ""


def test_space_steps_and_the_live_region_says_the_step(w):
    press(w, "step")
    assert w.simulation.total_steps == 1
    assert w._reach.announcement.startswith("step 1: from (0,0) ")
    assert w._reach.announcement.endswith(
        f"Q 0 → {qw.widget.announce.number(w.simulation.last.update.new_q)}"
    )


def test_the_arrows_move_a_cursor_shown_as_the_hovered_cell_and_enter_edits_there(w):
    press(w, "RIGHT")  # the first arrow puts the cursor on the agent
    assert w._mouse.hover == (0, 0)
    for key in ("RIGHT", "RIGHT", "DOWN", "UP", "DOWN"):
        press(w, key)
    assert w._mouse.hover == (2, 1)
    assert w._reach.announcement.startswith("(2,1) empty: Q UP 0")
    press(w, "apply")
    assert w.world.cell(2, 1) == qw.Cell.WALL
    assert w._reach.announcement == "(2,1) is now wall; what was learned is kept."
    for _ in range(9):  # the cursor stops at the edge
        press(w, "LEFT")
    assert w._mouse.hover == (0, 1)
    press(w, "blur")
    assert w._mouse.hover is None
    assert w.simulation.total_steps == 0


def test_enter_on_the_start_is_refused_in_words(w):
    press(w, "UP")
    press(w, "apply")
    assert w.world.cell(0, 0) == qw.Cell.START
    assert "cannot" in w._reach.announcement


def test_with_manual_play_the_arrows_move_the_agent(w):
    w.manual = True
    press(w, "RIGHT")
    press(w, "DOWN")
    assert w.simulation.position == (1, 1)
    assert w._mouse.hover is None
    assert w._reach.announcement.startswith("step 2: you moved DOWN from (1,0) to (1,1)")
    assert "arrow keys move the agent" in w._reach.grid_label


def test_the_grid_label_names_the_keys_and_the_edit_tool(w):
    w.edit_tool = "pit"
    w.step()
    assert w._reach.grid_label == (
        "Gridworld Simple, 5 by 5 cells. Keys: Space steps, R runs or pauses, "
        "arrow keys move a cursor, Enter toggles pit there."
    )


def test_every_named_control_exists_and_has_a_tooltip(w):
    classes = {}
    stack = [w._ui.box, w._drive.box]  # the controls, and Back, the timeline and Manual
    while stack:
        widget = stack.pop()
        stack.extend(getattr(widget, "children", ()))
        for css in getattr(widget, "_dom_classes", ()):
            classes[css] = widget
    assert set(NAMES) <= set(classes) and set(TOOLTIPS) <= set(classes)
    missing = [
        css
        for css, widget in classes.items()
        if css.startswith("qw-")
        and hasattr(widget, "tooltip")
        and not widget.tooltip
        and isinstance(widget, ipywidgets.ValueWidget | ipywidgets.Button)
        and not isinstance(widget, ipywidgets.HTML)
    ]
    assert missing == []


def test_unknown_messages_change_nothing(w):
    for content in ({"key": "nonsense"}, {}, "text"):
        w._reach._handle_custom_msg(content, [])
    assert w.simulation.total_steps == 0 and w.errors.text == ""


def test_table_caption_says_where_the_learning_is(w):
    w.train(3)
    table = w.table(digits=1)
    assert table.caption.startswith("Q table of Simple: 24 open states × 4 actions (episode 3")
    with pytest.raises(ValueError, match="digits"):
        w.table(digits=-1)


def test_space_and_r_wait_while_training_runs_in_the_background(w):
    w._runner._state = TRAINING  # as Train N sets it while its chunks run
    try:
        press(w, "step")
        press(w, "run")
        assert w.simulation.total_steps == 0 and not w.running
        assert w._reach.announcement.startswith("Training is running")
    finally:
        w._runner._state = IDLE
