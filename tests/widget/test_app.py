"""QLearningWidget without a browser: traits, controls, clicks, panels, save and load."""

from __future__ import annotations

import re

import numpy as np
import pytest
from traitlets import TraitError

import qwidget as qw
from qwidget.engine.world import Cell
from qwidget.widget.controls import SPEED_MAX

from .test_panels import text


def click(w, x: int, y: int, event: str = "mouse_down") -> None:
    """What the browser sends when the mouse is pressed (or moves) over cell (x, y)."""
    size = w.painter.grid.cell_size
    top = w.painter.canvas._canvases[-1]
    top._handle_frontend_event(None, {"event": event, "x": x * size + 3, "y": y * size + 3}, [])


def press(button) -> None:
    button.click()


# -- construction and repr --------------------------------------------------------------------


def test_defaults_follow_the_design(widget):
    assert (widget.alpha, widget.gamma, widget.epsilon, widget.speed) == (0.1, 0.9, 0.3, 200)
    assert (widget.preset, widget.edit_tool, widget.running) == ("Simple", "wall", False)
    learner = widget.simulation.learner
    assert (learner.alpha, learner.gamma, learner.epsilon, learner.seed) == (0.1, 0.9, 0.3, 0)
    assert widget.world is widget.simulation.world and widget.world.name == "Simple"
    assert widget.simulation.max_steps == 100
    assert "qw-root" in widget._dom_classes


def test_repr_is_short_and_deterministic(widget):
    assert repr(widget) == "QLearningWidget(preset='Simple', episode=0, step=0)"
    widget.train(3)
    widget.step()
    assert repr(widget) == "QLearningWidget(preset='Simple', episode=3, step=1)"
    assert widget._repr_mimebundle_()["text/plain"] == repr(widget)


def test_constructor_parameters_reach_the_engine():
    w = qw.QLearningWidget("cliff", alpha=0.5, gamma=0.8, epsilon=0.2, speed=0, seed=3)
    learner = w.simulation.learner
    assert w.preset == "Cliff" and w.world.name == "Cliff"
    assert (learner.alpha, learner.gamma, learner.epsilon, learner.seed) == (0.5, 0.8, 0.2, 3)
    assert w._ui.alpha.value == 0.5 and w._ui.speed.value == 0
    w.close()


def test_a_world_of_your_own_is_custom_and_restorable():
    world = qw.GridWorld.from_text("S.X\n..G", slip=0.1)
    w = qw.QLearningWidget(world=world, seed=0)
    assert w.preset == "Custom" and w.world is world and w.slip == 0.1
    assert ("Custom (3×2)", "Custom") in w._ui.preset.options
    w.set_cell(1, 0, "wall")
    press(w._ui.restore)
    assert w.world == world
    same = qw.QLearningWidget(world=qw.presets.load("Maze"))
    assert same.preset == "Maze"
    w.close()
    same.close()


def test_same_seed_same_run():
    a, b = qw.QLearningWidget(seed=5), qw.QLearningWidget(seed=5)
    a.train(20)
    b.train(20)
    assert np.array_equal(a.simulation.learner.q, b.simulation.learner.q)
    a.close()
    b.close()


# -- traits -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("alpha", 0.0, r"alpha must be in \(0, 1\], got 0.0"),
        ("alpha", 1.5, r"alpha must be in \(0, 1\], got 1.5"),
        ("gamma", -0.1, r"gamma must be in \[0, 1\], got -0.1"),
        ("epsilon", float("nan"), r"epsilon must be finite, got nan"),
        ("epsilon_decay", 2.0, r"epsilon_decay must be in \[0, 1\]"),
        ("slip", 1.01, r"slip must be in \[0, 1\]"),
        ("speed", -10, rf"speed must be in \[0, {SPEED_MAX}\] milliseconds per step, got -10"),
        ("speed", 5000, r"got 5000"),
        ("preset", "Moon", r"unknown preset 'Moon'; choose one of: Simple, Walls"),
        ("preset", "Custom", r"unknown preset 'Custom'"),
        ("edit_tool", "start", r"unknown edit_tool 'start'; choose one of: wall, pit, goal, empty"),
        ("method", "td3", r"unknown method 'td3'; choose one of: q-learning, sarsa"),
        ("pit_mode", "lava", r"unknown pit_mode 'lava'; choose one of: terminal, restart"),
        ("alpha", "fast", r"alpha must be a number, got 'fast'"),
    ],
)
def test_invalid_values_raise_trait_error_and_change_nothing(widget, name, value, message):
    before = getattr(widget, name)
    learner = widget.simulation.learner
    params = (learner.alpha, learner.gamma, learner.epsilon, widget.world)
    with pytest.raises(TraitError, match=message) as caught:
        setattr(widget, name, value)
    # One qwidget class: a TraitError for ipywidgets users, a ValueError like the engine's.
    assert type(caught.value) is qw.InvalidValue and isinstance(caught.value, ValueError)
    assert getattr(widget, name) == before
    assert (learner.alpha, learner.gamma, learner.epsilon, widget.world) == params


def test_invalid_constructor_arguments_raise_trait_error():
    with pytest.raises(TraitError, match="alpha must be in"):
        qw.QLearningWidget(alpha=2)
    with pytest.raises(TraitError, match="seed must be"):
        qw.QLearningWidget(seed=-1)
    with pytest.raises(TraitError, match="world must be a qwidget.GridWorld"):
        qw.QLearningWidget(world="S.G")


def test_names_are_normalised(widget):
    widget.method = "Expected Sarsa"
    widget.edit_tool = "Pit"
    widget.preset = "frozenlake4x4"
    assert (widget.method, widget.edit_tool, widget.preset) == (
        "expected-sarsa",
        "pit",
        "FrozenLake4x4",
    )


@pytest.mark.parametrize(
    ("name", "control", "value"),
    [
        ("alpha", "alpha", 0.5),
        ("gamma", "gamma", 0.25),
        ("epsilon", "epsilon", 0.05),
        ("speed", "speed", 50),
        ("method", "method", "sarsa"),
        ("decay_epsilon", "decay", True),
        ("epsilon_decay", "epsilon_decay", 0.95),
        ("epsilon_min", "epsilon_min", 0.1),
        ("slip", "slip", 0.2),
        ("pit_mode", "pit_mode", "restart"),
        ("show_policy", "policy", True),
        ("preset", "preset", "Maze"),
    ],
)
def test_traits_and_controls_move_together_without_ping_pong(widget, name, control, value):
    control = getattr(widget._ui, control)
    changes = []
    widget.observe(changes.append, name)
    setattr(widget, name, value)
    assert control.value == value and len(changes) == 1
    default = changes[0]["old"]
    control.value = default
    assert getattr(widget, name) == default and len(changes) == 2


def test_a_value_the_slider_cannot_show_is_kept(widget):
    widget.alpha = 0.005
    assert widget._ui.alpha.value == 0.01  # the slider clamps what it shows...
    assert widget.alpha == 0.005 == widget.simulation.learner.alpha  # ...not the value


# -- controls drive the engine ----------------------------------------------------------------


def test_learning_sliders_change_the_learner_and_keep_q(widget):
    widget.train(5)
    q = widget.simulation.learner.q.copy()
    widget._ui.alpha.value = 0.7
    widget._ui.gamma.value = 0.5
    widget._ui.epsilon.value = 0.1
    learner = widget.simulation.learner
    assert (learner.alpha, learner.gamma, learner.epsilon) == (0.7, 0.5, 0.1)
    assert np.array_equal(learner.q, q) and widget.simulation.episode == 5


def test_speed_slider_and_its_label(widget):
    widget._ui.speed.value = 0
    assert widget.speed == 0 and "fastest" in widget._ui.speed_label.value
    widget.speed = 350
    assert "350 ms/step" in widget._ui.speed_label.value


def test_switching_the_environment_resets_learning_with_its_own_rules(widget):
    widget.train(5)
    widget._ui.preset.value = "CliffWalking"
    sim = widget.simulation
    assert sim.world.name == "CliffWalking" and sim.episode == 0
    assert not sim.learner.q.any() and sim.max_steps == 1000
    assert widget.pit_mode == "restart" and widget._ui.pit_mode.value == "restart"
    assert widget.painter.canvas.width == 12 * widget.painter.grid.cell_size + 1
    widget._ui.preset.value = "FrozenLake4x4"
    assert widget.slip == pytest.approx(2 / 3) and widget.world.slip == pytest.approx(2 / 3)
    assert "afresh" in widget.panels.status.value


def test_every_preset_is_offered(widget):
    assert [value for _, value in widget._ui.preset.options] == qw.presets.names()


def test_switching_the_algorithm_keeps_the_map_and_resets_learning(widget):
    widget.set_cell(2, 2, "wall")
    widget.train(3)
    widget._ui.method.value = "double-q"
    learner = widget.simulation.learner
    assert learner.method == "double-q" and learner.q_a is not None
    assert widget.world.cell(2, 2) == Cell.WALL and widget.simulation.episode == 0
    record = widget.step()
    assert record.update.method == "double-q"
    assert "Q<sub>" in widget.panels.update.value


def test_epsilon_decay_on_and_off(widget):
    widget._ui.decay.value = True
    widget._ui.epsilon_decay.value = 0.9
    widget.train(2)
    learner = widget.simulation.learner
    assert learner.epsilon == pytest.approx(0.3 * 0.9 * 0.9)
    assert "ε now 0.243" in text(widget.panels.stats.value)
    widget._ui.decay.value = False
    assert learner.epsilon == 0.3 and learner.epsilon_decay == 1.0
    widget.train(1)
    assert learner.epsilon == 0.3


def test_the_floor_never_lifts_epsilon_above_the_slider(widget):
    widget.epsilon = 0.0
    widget.decay_epsilon = True
    widget.epsilon_min = 0.2
    widget.train(1)
    assert widget.simulation.learner.epsilon == 0.0


def test_slip_and_pit_mode_change_the_rules_and_keep_q(widget):
    widget.train(5)
    q = widget.simulation.learner.q.copy()
    widget._ui.slip.value = 0.3
    widget._ui.pit_mode.value = "restart"
    assert widget.world.slip == 0.3 and widget.world.pit == "restart"
    assert np.array_equal(widget.simulation.learner.q, q)


def test_show_policy_draws_arrows(widget, sent):
    widget.train(20)
    sent.clear()
    widget._ui.policy.value = True
    assert "fillPolygons" in sent.commands()


def test_edit_tool_buttons(widget):
    press(widget._ui.tools["goal"])
    assert widget.edit_tool == "goal"
    styles = {name: b.button_style for name, b in widget._ui.tools.items()}
    assert styles == {"wall": "", "pit": "", "goal": "primary", "empty": "", "reward": ""}
    assert "qw-tool-goal" in widget._ui.tools["goal"]._dom_classes


def test_step_button_fills_the_panels_with_the_engines_numbers(widget):
    press(widget._ui.step)
    record = widget.simulation.last
    shown = text(widget.panels.update.value)
    assert f"= {qw.widget.panels.number(record.update.new_q)}" in shown
    assert f"{record.choice.roll:.3f}" in text(widget.panels.choice.value)
    assert "1 Step" in text(widget.panels.stats.value)
    assert (
        text(widget.panels.log.value).count("exploit")
        + text(widget.panels.log.value).count("explore")
        == 1
    )


def test_reset_agent_keeps_q_and_reset_all_forgets(widget):
    widget.train(5)
    for _ in range(3):
        widget.step()
    q = widget.simulation.learner.q.copy()
    press(widget._ui.reset_agent)
    assert widget.simulation.state == widget.world.start and widget.simulation.step_in_episode == 0
    assert np.array_equal(widget.simulation.learner.q, q) and widget.simulation.episode == 5
    press(widget._ui.reset_all)
    sim = widget.simulation
    assert not sim.learner.q.any() and sim.episode == 0 and sim.total_steps == 0
    assert sim.last is None and "Waiting" in widget.panels.update.value


def test_train_runs_episodes_and_repaints_once(widget, monkeypatch):
    renders = []
    original = widget.render
    monkeypatch.setattr(widget, "render", lambda full=False: renders.append(full) or original(full))
    rewards = widget.train(50)
    assert len(rewards) == 50 and widget.simulation.episode == 50
    assert renders == [False]
    assert widget._ui.progress.value == 50
    assert "Trained 50 episodes" in widget.panels.status.value


# -- the canvas: clicks, hover, reload --------------------------------------------------------


def test_clicking_a_cell_with_the_wall_tool_toggles_a_wall(widget):
    click(widget, 2, 1)
    assert widget.world.cell(2, 1) == Cell.WALL
    assert "now wall" in widget.panels.status.value
    click(widget, 2, 1)
    assert widget.world.cell(2, 1) == Cell.EMPTY


@pytest.mark.parametrize("tool", ["wall", "pit", "goal", "empty"])
def test_the_start_cannot_be_changed_by_a_click(widget, tool):
    widget.edit_tool = tool
    click(widget, 0, 0)
    assert widget.world.cell(0, 0) == Cell.START
    status = widget.panels.status.value
    assert "cannot be changed" in status and "qw-warn" in status
    assert widget.errors.outputs == ()


def test_set_cell_toggles_and_refuses_the_start_and_the_last_goal(widget):
    assert widget.set_cell(1, 1, "pit") == Cell.PIT
    assert widget.set_cell(1, 1, "pit") == Cell.EMPTY
    assert widget.set_cell(3, 3, Cell.GOAL) == Cell.GOAL
    assert widget.set_cell(4, 4, "goal") == Cell.EMPTY  # another goal is left
    with pytest.raises(ValueError, match="cannot be changed"):
        widget.set_cell(0, 0, "wall")
    with pytest.raises(ValueError, match="only goal"):
        widget.set_cell(3, 3, "wall")
    with pytest.raises(ValueError, match="unknown cell type"):
        widget.set_cell(1, 1, "lava")
    with pytest.raises(ValueError, match="off the grid"):
        widget.set_cell(9, 9, "wall")
    with pytest.raises(ValueError, match="start cannot be moved"):
        widget.set_cell(2, 2, "start")


def test_edits_keep_what_was_learned_and_move_a_walled_in_agent(widget):
    widget.train(10)
    while widget.simulation.state == widget.world.start:
        widget.step()
    x, y = widget.simulation.position
    q = widget.simulation.learner.q.copy()
    widget.set_cell(x, y, "wall")
    assert widget.simulation.state == widget.world.start
    assert not widget.simulation.learner.q[widget.world.state_of(x, y)].any()
    q[widget.world.state_of(x, y)] = 0
    assert np.array_equal(widget.simulation.learner.q, q)


def test_hover_shows_the_cells_q_values_and_a_highlight(widget, sent):
    widget.train(30)
    q = widget.simulation.learner.q[widget.world.state_of(1, 0)]
    sent.clear()
    click(widget, 1, 0, "mouse_move")
    shown = text(widget.panels.hover.value)
    assert shown.startswith("Cell (1,0) :") and f"↑ {q[0]:.2f}" in shown
    assert "strokeRect" in sent.commands()
    sent.clear()
    click(widget, 1, 0, "mouse_move")  # the same cell again: nothing to send
    assert sent.messages == []
    widget.painter.canvas._canvases[-1]._handle_frontend_event(
        None, {"event": "mouse_out", "x": 0, "y": 0}, []
    )
    assert "Hover over a cell" in widget.panels.hover.value


def test_client_ready_repaints_everything(widget, sent):
    widget.train(10)
    widget.render()
    sent.clear()
    widget.painter.canvas._canvases[-1]._handle_frontend_event(None, {"event": "client_ready"}, [])
    commands = sent.commands()
    assert commands[0] == "switchCanvas"
    assert commands.count("fillStyledRects") == 2 and "fillText" in commands


def test_callback_errors_are_shown_in_the_widget(widget, monkeypatch):
    def broken():
        raise ZeroDivisionError("a bug in a callback")

    monkeypatch.setattr(widget.simulation, "step", broken)
    press(widget._ui.step)
    shown = "".join(output.get("text", "") for output in widget.errors.outputs)
    assert "ZeroDivisionError: a bug in a callback" in shown
    assert widget.errors.layout.display == "flex"
    widget.errors.clear()
    assert widget.errors.outputs == () and widget.errors.layout.display == "none"


# -- save, load, close ------------------------------------------------------------------------


def test_save_and_load_through_the_widget(widget, tmp_path):
    widget.set_cell(2, 2, "wall")
    widget.train(15)
    widget.step()
    path = tmp_path / "experiment.json"
    widget.save(path)
    loaded = qw.QLearningWidget.load(path)
    assert loaded.preset == "Custom" and loaded.world == widget.world
    assert np.array_equal(loaded.simulation.learner.q, widget.simulation.learner.q)
    assert repr(loaded) == repr(widget).replace("'Simple'", "'Custom'")
    assert loaded.step().update == widget.step().update  # continues exactly
    fresh = qw.QLearningWidget(seed=1)
    fresh.set_simulation(qw.Simulation.load(path))
    assert fresh.simulation.episode == 15 and fresh.preset == "Custom"
    for w in (loaded, fresh):
        w.close()


def test_loading_an_unedited_preset_keeps_its_name(widget, tmp_path):
    widget._ui.preset.value = "Walls"
    widget._ui.method.value = "sarsa"
    widget.train(4)
    path = tmp_path / "walls.json"
    widget.save(path)
    loaded = qw.QLearningWidget.load(path)
    assert loaded.preset == "Walls" and loaded.method == "sarsa"
    assert loaded._ui.method.value == "sarsa"
    loaded.close()


def test_close_closes_the_parts(widget):
    parts = [widget.painter.canvas, widget._ui.run, widget.painter.canvas._canvases[0]]
    widget.close()
    assert all(part.comm is None for part in parts)


def test_every_important_part_has_a_css_class(widget):
    classes = set()

    def walk(node):
        classes.update(getattr(node, "_dom_classes", ()))
        for child in getattr(node, "children", ()):
            walk(child)

    walk(widget)
    wanted = (
        "qw-root qw-canvas qw-step qw-run qw-reset-agent qw-reset-all qw-train qw-progress "
        "qw-episodes qw-stats qw-qupdate qw-choice qw-log qw-curve qw-preset qw-method "
        "qw-alpha qw-gamma qw-epsilon qw-speed qw-tool-wall qw-tool-pit qw-tool-goal "
        "qw-tool-empty qw-status qw-hover qw-errors qw-policy qw-slip qw-pit-mode qw-decay"
    )
    assert set(wanted.split()) <= classes
    assert not re.search(r"\bqw-[A-Z]", " ".join(classes))


# -- views, numbers, dynamic programming ------------------------------------------------------


def test_the_view_is_a_trait_with_a_dropdown(widget):
    assert widget.view == "q" and widget._ui.view.value == "q"
    widget.view = "error"
    assert widget._ui.view.value == "error" and widget.painter._shown.view == "error"
    widget._ui.view.value = "visits"
    assert widget.view == "visits" and widget.painter._shown.view == "visits"
    assert widget.panels.note.value  # the visits view has a line under the grid
    with pytest.raises(TraitError, match=r"unknown view 'heat'; choose one of: q, q\*, error"):
        widget.view = "heat"
    widget.show_numbers = True
    assert widget._ui.numbers.value and widget.painter._shown.options[3]


def test_q_star_is_computed_once_per_map_rule_and_gamma(widget):
    widget.view = "error"
    computed = widget._planner.optimal.computed
    for _ in range(20):
        widget.step()
    assert widget._planner.optimal.computed == computed == 1
    widget.gamma = 0.8
    assert widget._planner.optimal.computed == 2
    widget.slip = 0.1
    assert widget._planner.optimal.computed == 3
    widget.view = "q"
    widget.gamma = 0.7
    assert widget._planner.optimal.computed == 3  # no view needs it


def test_sweeps_reach_q_star(widget):
    for _ in range(300):
        record = widget.sweep()
    assert isinstance(record, qw.Sweep) and record.largest_change < 1e-9
    q_star = qw.value_iteration(widget.world, widget.gamma)
    assert np.max(np.abs(widget.simulation.learner.q - q_star)) < 1e-9
    assert "Largest |ΔQ|" in text(widget.panels.update.value)
    assert "DP optimality sweep" in text(widget.panels.log.value)


def test_evaluation_and_improvement_alternated_reach_q_star(widget):
    assert np.allclose(widget.dp_policy[widget.world.open_states], 0.25)
    for _ in range(30):
        for _ in range(40):
            widget.sweep(kind="evaluation")
        widget.improve()
    q_star = qw.value_iteration(widget.world, widget.gamma)
    assert np.max(np.abs(widget.simulation.learner.q - q_star)) < 1e-6
    best = qw.optimal_actions(q_star)
    taken = widget.dp_policy > 0
    assert np.all(best[taken]) and widget.improve() == 0


def test_sweeps_and_steps_mix_and_the_log_says_which_changed_q(widget):
    widget.step()
    widget.sweep()
    widget.step()
    lines = [line for line in re.split(r"(?=\d+:\d+ |DP )", text(widget.panels.log.value))]
    assert any(line.startswith("DP optimality sweep") for line in lines)
    assert isinstance(widget.simulation.log[1], qw.Sweep)
    assert isinstance(widget.simulation.last, qw.StepRecord)


def test_the_dp_buttons_pause_sweep_and_show_the_policy(widget):
    press(widget._ui.sweep)
    assert widget.simulation.last.kind == "optimality" and not widget.show_dp_policy
    press(widget._ui.evaluate)
    assert widget.simulation.last.kind == "evaluation" and widget.show_dp_policy
    widget.show_dp_policy = False
    press(widget._ui.improve)
    assert widget.show_dp_policy and "Policy improvement" in text(widget.panels.status.value)
    assert widget._ui.dp_policy.value
    assert np.array_equal(widget.painter._shown.dp_policy, widget.dp_policy)


def test_the_dp_policy_is_an_array_checked_and_reset(widget):
    with pytest.raises(TraitError, match="policy"):
        widget.dp_policy = lambda state: 0
    with pytest.raises(ValueError, match="sum to 1"):
        widget.dp_policy = np.ones((widget.world.n_states, 4))
    widget.dp_policy = np.full(widget.world.n_states, qw.Action.RIGHT)
    assert widget.dp_policy[widget.world.start].tolist() == [0, 0, 0, 1]
    with pytest.raises(ValueError, match="read-only"):
        widget.dp_policy[0, 0] = 1.0
    widget.set_cell(2, 2, "wall")
    assert widget.dp_policy[widget.world.state_of(2, 2)].sum() == 0
    widget.set_cell(2, 2, "wall")  # open again: uniform there
    assert widget.dp_policy[widget.world.state_of(2, 2)].tolist() == [0.25] * 4
    assert widget.dp_policy[widget.world.start].tolist() == [0, 0, 0, 1]
    widget.reset_all()
    assert widget.dp_policy[widget.world.start].tolist() == [0.25] * 4
    widget.dp_policy = np.full(widget.world.n_states, qw.Action.RIGHT)
    widget.method = "sarsa"  # learning starts afresh, and so does π
    assert widget.dp_policy[widget.world.start].tolist() == [0.25] * 4
    with pytest.raises(TraitError, match="sweep kind"):
        widget.sweep("sideways")


def test_a_slip_shows_in_the_choice_panel(widget):
    widget.slip = 0.4
    while not widget.step().slipped:
        pass
    record = widget.simulation.last
    said = (
        f"chose {qw.Action(record.action).name}, slipped {qw.Action(record.moved).name} "
        "(chance 0.2)"
    )
    assert said in text(widget.panels.choice.value) and said in text(widget.panels.log.value)
