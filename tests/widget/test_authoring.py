"""A teacher's exercise: controls shown and locked, rewards, the Reward tool (no browser)."""

from __future__ import annotations

import ipywidgets as widgets
import numpy as np
import pytest

import qwidget as qw
from qwidget.engine.world import Cell
from qwidget.widget import InvalidValue, scene
from qwidget.widget.authoring import CONTROL_NAMES

from .test_app import click, press
from .test_panels import text


def shows(widget) -> bool:
    return widget.layout.display != "none"


@pytest.fixture
def gamma_only():
    w = qw.QLearningWidget(preset="Simple", seed=0, controls=["gamma", "run", "step"])
    yield w
    w.close()


# -- controls= and locked= --------------------------------------------------------------------


def test_only_the_named_controls_show(gamma_only):
    ui = gamma_only._ui
    assert shows(ui.gamma) and shows(ui.run) and shows(ui.step)
    for hidden in (ui.alpha, ui.epsilon, ui.preset, ui.train, ui.sweep, ui.slip, ui.view):
        assert not shows(hidden)
    assert not any(shows(button) for button in ui.tools.values())
    assert not any(shows(field) for field in ui.rewards.values())
    assert gamma_only.controls == ("gamma", "run", "step")


def test_rows_and_labels_left_without_controls_are_hidden(gamma_only):
    header, sliders, rules, options, rewards, planning, bottom = gamma_only._ui.box.children
    assert not any(shows(slider) for slider in rules.children)  # Q-learning uses none of them
    assert shows(header) and shows(sliders)
    assert not shows(options) and not shows(rewards) and not shows(planning)
    assert not shows(bottom)  # the edit tools and Train: none of them asked for


def test_a_label_shows_while_one_of_its_controls_does():
    w = qw.QLearningWidget(controls=["pit_mode", "slip"])
    row = w._ui.box.children[3].children  # header, sliders, the rules' sliders, options
    labels = [c for c in row if isinstance(c, widgets.HTML) and "pits" in c.value]
    assert labels and shows(labels[0])
    w.controls = ["slip"]
    assert not shows(labels[0]) and shows(w._ui.slip)
    w.close()


def test_every_control_shows_by_default(widget):
    ui = widget._ui
    assert widget.controls == tuple(CONTROL_NAMES) and widget.locked == ()
    assert all(shows(c) for c in (ui.alpha, ui.run, ui.train, ui.sweep, *ui.rewards.values()))


def test_a_locked_control_shows_disabled_and_python_still_sets_it():
    w = qw.QLearningWidget(preset="Simple", controls=["gamma", "step"], locked=["gamma"])
    assert shows(w._ui.gamma) and w._ui.gamma.disabled
    assert "qw-locked" in w._ui.gamma._dom_classes
    assert not w._ui.step.disabled
    w.gamma = 0.5  # the teacher's own cell
    assert w.simulation.learner.gamma == 0.5 and w._ui.gamma.value == 0.5
    w.close()


def test_a_click_on_a_locked_button_does_nothing_but_the_method_works(widget):
    widget.locked = ["step", "reset_all"]
    assert widget._ui.step.disabled and widget._ui.reset_all.disabled
    press(widget._ui.step)
    assert widget.simulation.total_steps == 0
    widget.step()
    assert widget.simulation.total_steps == 1
    widget.locked = []
    assert not widget._ui.step.disabled
    press(widget._ui.step)
    assert widget.simulation.total_steps == 2


def test_training_does_not_unlock_a_locked_button(widget):
    widget.locked = ["run", "sweep"]
    widget._ui.show_training(True)
    widget._ui.show_training(False)
    assert widget._ui.run.disabled and widget._ui.sweep.disabled
    assert not widget._ui.step.disabled  # unlocked ones come back


@pytest.mark.parametrize("exercise", [{"locked": ["tool"]}, {"controls": ["run", "step"]}])
def test_a_locked_or_hidden_map_refuses_clicks_but_not_python(exercise):
    w = qw.QLearningWidget(preset="Simple", seed=0, **exercise)
    assert text(w.panels.status.value) == "In this exercise the map cannot be edited."
    world = w.world
    click(w, 2, 1)
    assert w.world is world
    assert "locked" in text(w.panels.status.value)
    assert w.set_cell(2, 1, "wall") == Cell.WALL
    w.close()


def test_tool_is_short_for_edit_tool():
    w = qw.QLearningWidget(locked=["tool", "edit_tool"])
    assert w.locked == ("edit_tool",)
    assert all(button.disabled for button in w._ui.tools.values())
    assert w._ui.cell_reward.disabled
    w.close()


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"controls": ["gama"]}, r"unknown control 'gama' in controls; allowed: alpha, gamma"),
        ({"locked": ["run", 3]}, r"unknown control 3 in locked; allowed: .*sweep"),
        ({"controls": 5}, r"controls must be a list of control names"),
    ],
)
def test_unknown_control_names_are_refused(arguments, message):
    with pytest.raises(InvalidValue, match=message):
        qw.QLearningWidget(**arguments)


def test_a_refused_list_leaves_the_exercise_as_it_was(gamma_only):
    with pytest.raises(ValueError, match="unknown control 'speeed'"):
        gamma_only.controls = ["speeed"]
    with pytest.raises(ValueError, match="allowed: .*reset_agent"):
        gamma_only.locked = ["everything"]
    assert gamma_only.controls == ("gamma", "run", "step") and gamma_only.locked == ()
    assert not shows(gamma_only._ui.alpha)


def test_a_single_name_is_a_list_of_one():
    w = qw.QLearningWidget(controls="gamma")
    assert w.controls == ("gamma",) and shows(w._ui.gamma) and not shows(w._ui.run)
    w.close()


# -- rewards ----------------------------------------------------------------------------------


def test_rewards_follow_the_world(widget):
    assert widget.rewards == widget.world.rewards == qw.Rewards()
    assert widget._ui.rewards["goal"].value == 100.0
    widget.preset = "Cliff"
    assert widget.rewards == qw.presets.load("Cliff").rewards


def test_new_rewards_keep_q_and_change_q_star(widget):
    widget.train(30)
    q = widget.simulation.learner.q.copy()
    widget.view = "q*"
    before = widget._picture().values.copy()
    widget.rewards = qw.Rewards(step=-1, wall=-5, pit=-100, goal=10)
    assert widget.world.rewards.goal == 10.0
    assert np.array_equal(widget.simulation.learner.q, q)  # Q kept: the agent relearns
    after = widget._picture().values
    assert not np.allclose(before, after)  # Q* of the new rules, not the old cache
    assert widget._ui.rewards["goal"].value == 10.0
    status = text(widget.panels.status.value)
    assert (
        status == "Rewards now: step -1, wall -5, pit -100, goal 10: Q is kept, the agent relearns."
    )
    widget.step()
    assert widget.simulation.last.reward in (-1.0, -5.0, -100.0, 10.0)


def test_a_dict_of_fields_makes_rewards(widget):
    widget.rewards = {"step": -0.04, "goal": 1.0, "pit": -1.0, "wall": -0.04}
    assert widget.rewards == qw.Rewards(step=-0.04, wall=-0.04, pit=-1.0, goal=1.0)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (qw.Rewards, "rewards must be a qwidget.Rewards"),
        ("lots", "rewards must be a qwidget.Rewards"),
        ({"goal": float("nan")}, "goal must be finite, got nan"),
        ({"step": float("inf")}, "step must be finite, got inf"),
        ({"pit": "deep"}, "pit must be a number"),
        ({"gold": 5}, r"unknown rewards \['gold'\]; allowed: step, wall, pit, goal, noise"),
    ],
)
def test_bad_rewards_are_refused_and_the_old_ones_stay(widget, value, message):
    widget.rewards = qw.Rewards(goal=50)
    world = widget.world
    with pytest.raises(InvalidValue, match=message):
        widget.rewards = value
    assert widget.rewards == qw.Rewards(goal=50) and widget.world is world


def test_the_number_fields_set_the_rewards(widget):
    widget._ui.rewards["step"].value = -2.0
    assert widget.rewards.step == -2.0 and widget.world.rewards.step == -2.0
    widget._ui.rewards["noise"].value = 0.5
    assert widget.world.rewards.noise == 0.5


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -1.0])
def test_a_bad_number_typed_is_refused_with_a_message_and_put_back(widget, bad):
    field = widget._ui.rewards["noise" if bad == -1.0 else "pit"]
    old = field.value
    field.value = bad
    assert field.value == old
    assert widget.rewards == qw.Rewards()
    status = text(widget.panels.status.value)
    assert status.startswith("Refused:") and "the rewards stay" in status
    assert widget.errors.text == ""


def test_rewards_are_saved_and_loaded(widget, tmp_path):
    widget.rewards = qw.Rewards(step=-0.5, goal=20)
    widget.set_cell_reward(2, 0, 7.5)
    widget.save(tmp_path / "run.json")
    loaded = qw.QLearningWidget.load(tmp_path / "run.json")
    assert loaded.rewards == qw.Rewards(step=-0.5, goal=20)
    assert loaded.world.cell_reward(2, 0) == 7.5
    assert loaded._ui.rewards["step"].value == -0.5
    loaded.close()


def test_restoring_the_map_restores_the_rewards(widget):
    widget.rewards = qw.Rewards(goal=1)
    widget.set_cell_reward(1, 1, 3.0)
    widget.restore_map()
    assert widget.rewards == qw.Rewards() and not widget.world.cell_rewards


# -- the Reward tool --------------------------------------------------------------------------


def test_the_reward_tool_gives_a_clicked_cell_its_own_reward_and_back(widget):
    widget.train(10)
    q = widget.simulation.learner.q.copy()
    press(widget._ui.tools["reward"])
    assert widget.edit_tool == "reward"
    widget._ui.cell_reward.value = 25.0
    click(widget, 2, 0)
    assert widget.world.cell_reward(2, 0) == 25.0 and widget.world.cell(2, 0) == Cell.EMPTY
    assert np.array_equal(widget.simulation.learner.q, q)
    assert "(2,0) now pays +25" in text(widget.panels.status.value)
    click(widget, 2, 0)  # the same value again: back to what an empty cell pays
    assert (2, 0) not in widget.world.cell_rewards
    assert "(2,0) pays what an empty cell pays again (-1)" in text(widget.panels.status.value)


def test_the_reward_tool_refuses_a_wall_and_an_impossible_value(widget):
    widget.set_cell(2, 1, "wall")
    widget.edit_tool = "reward"
    world = widget.world
    click(widget, 2, 1)
    assert widget.world is world and "wall" in text(widget.panels.status.value)
    widget._ui.cell_reward.value = 1e12
    click(widget, 1, 0)
    assert widget.world is world and text(widget.panels.status.value).startswith("Refused")
    assert widget.errors.text == ""


def test_set_cell_reward_checks_its_value(widget):
    assert widget.set_cell_reward(1, 0, -3) == -3.0
    with pytest.raises(InvalidValue, match="finite"):
        widget.set_cell_reward(1, 0, float("nan"))
    with pytest.raises(InvalidValue):
        widget.set_cell_reward(99, 0, 1.0)
    assert widget.world.cell_reward(1, 0) == -3.0
    assert widget.set_cell_reward(1, 0, None) == widget.world.rewards.step


def test_a_cells_own_reward_is_drawn_as_a_tag(widget, sent):
    sent.clear()
    widget.set_cell_reward(2, 0, 10.0)
    assert "fillRects" in sent.commands() and "fillText" in sent.commands()
    tags = scene.reward_tags(widget.world, widget.painter.grid)
    assert [(tag.text, tag.rgb) for tag in tags] == [("+10", scene.REWARD_TEXT_RGB[1])]
    widget.set_cell_reward(2, 0, -2.5)
    tags = scene.reward_tags(widget.world, widget.painter.grid)
    assert [(tag.text, tag.rgb) for tag in tags] == [("-2.5", scene.REWARD_TEXT_RGB[-1])]


def test_hovering_a_cell_with_its_own_reward_says_it(widget):
    widget.set_cell_reward(2, 0, 10.0)
    click(widget, 2, 0, "mouse_move")
    assert "entering it pays +10, its own reward" in text(widget.panels.hover.value)


def test_an_exercise_leaves_what_others_hid_or_disabled_alone(widget):
    widget._ui.restore.layout.display = "none"  # hidden by some other concern
    widget._ui.show_training(True)  # Run, Step and the sweeps wait for a training
    widget.locked = ["step"]
    widget.controls = None
    assert widget._ui.run.disabled and widget._ui.sweep.disabled
    assert not shows(widget._ui.restore)
    widget.locked = []
    assert widget._ui.step.disabled  # still training: unlocking does not enable it early
    widget._ui.show_training(False)
    assert not widget._ui.step.disabled and not widget._ui.run.disabled
