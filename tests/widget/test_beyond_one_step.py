"""The widget and the rules beyond one step: n-step Sarsa, Sarsa(λ), Dyna-Q/Q+, and the
scheduled worlds of chapter 8 (the Python side; tests/browser has the screen)."""

from __future__ import annotations

import re
from html import unescape

import numpy as np
import pytest
from traitlets import TraitError

import qwidget as qw
from qwidget.engine.agents import ALL_METHODS, BEYOND_ONE_STEP, METHODS
from qwidget.widget import beyond, panels, views
from qwidget.widget.canvas import GridView

RULES = ("n_step", "lam", "planning_steps", "kappa")


def text(html: str) -> str:
    """What a person reads of ``html``: no tags, entities resolved, spaces collapsed."""
    return " ".join(unescape(re.sub(r"<[^>]+>", " ", html)).split())


def shown(w: qw.QLearningWidget) -> set[str]:
    """The rule parameters whose slider is on screen."""
    sliders = w._ui.rules
    if sliders.row.layout.display == "none":
        return set()
    return {name for name in RULES if getattr(sliders, name).layout.display != "none"}


@pytest.fixture
def maze():
    """A widget on the Dyna maze with the book's rules; closed afterwards."""
    made = []

    def make(**kwargs):
        kwargs = {"preset": "DynaMaze", "seed": 0, "gamma": 0.95, "epsilon": 0.1} | kwargs
        made.append(qw.QLearningWidget(**kwargs))
        return made[-1]

    yield make
    for w in made:
        w.close()


# -- the menu and the parameters ---------------------------------------------------------------


def test_the_algorithm_menu_offers_every_rule_under_its_name(widget):
    assert widget._ui.method.options == tuple((label, key) for key, label in ALL_METHODS.items())
    widget.method = "Sarsa(λ)"  # the label shown is accepted too
    assert widget.method == "sarsa-lambda" and widget.simulation.learner.method == "sarsa-lambda"
    widget._ui.method.value = "dyna-q+"
    assert widget.simulation.learner.method == "dyna-q+"


@pytest.mark.parametrize("method", list(ALL_METHODS))
def test_only_the_sliders_of_the_chosen_rule_are_shown(widget, method):
    widget.method = method
    assert shown(widget) == set(beyond.uses(method))
    if method in METHODS:
        assert widget._ui.rules.row.layout.display == "none"  # no empty row either


def test_the_parameters_start_at_the_engines_defaults():
    w = qw.QLearningWidget()
    fresh = qw.QLearner(4)
    assert [getattr(w, name) for name in RULES] == [getattr(fresh, name) for name in RULES]
    assert [getattr(w._ui.rules, name).value for name in RULES] == [4, 0.9, 10, 1e-4]
    w.close()


def test_constructor_arguments_reach_the_learner_and_the_sliders(maze):
    w = maze(method="n-step-sarsa", n_step=7)
    assert w.simulation.learner.n_step == 7 and w._ui.rules.n_step.value == 7
    w = maze(method="dyna-q+", planning_steps=50, kappa=0.001)
    learner = w.simulation.learner
    assert (learner.planning_steps, learner.kappa) == (50, 0.001)
    assert shown(w) == {"planning_steps", "kappa"}


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("n_step", 0, r"n_step must be a positive integer, got 0"),
        ("n_step", 2.5, r"n_step must be a positive integer, got 2.5"),
        ("n_step", True, r"n_step must be a positive integer, got True"),
        ("lam", 1.5, r"lam must be in \[0, 1\], got 1.5"),
        ("lam", float("nan"), r"lam must be finite, got nan"),
        ("planning_steps", -1, r"planning_steps must be a non-negative integer, got -1"),
        ("planning_steps", "ten", r"planning_steps must be a non-negative integer, got 'ten'"),
        ("kappa", -0.1, r"kappa must be at least 0, got -0.1"),
        ("kappa", float("inf"), r"kappa must be finite, got inf"),
    ],
)
def test_bad_rule_parameters_are_refused_and_change_nothing(maze, name, value, message):
    method = {"n_step": "n-step-sarsa", "lam": "sarsa-lambda"}.get(name, "dyna-q+")
    w = maze(method=method)
    learner = w.simulation.learner
    before = (getattr(w, name), getattr(learner, name), getattr(w._ui.rules, name).value)
    with pytest.raises(TraitError, match=message) as caught:
        setattr(w, name, value)
    assert type(caught.value) is qw.InvalidValue and isinstance(caught.value, ValueError)
    assert (getattr(w, name), getattr(learner, name), getattr(w._ui.rules, name).value) == before
    assert w.simulation.learner is learner
    with pytest.raises(TraitError, match=message):
        maze(method=method, **{name: value})


def test_a_slider_changes_the_learner_in_place_keeping_what_was_learned(maze):
    w = maze(method="sarsa-lambda", lam=0.9)
    for _ in range(40):
        w.step()
    learner, q = w.simulation.learner, w.simulation.learner.q.copy()
    w._ui.rules.lam.value = 0.5
    assert w.lam == 0.5 and w.simulation.learner is learner and learner.lam == 0.5
    assert np.array_equal(learner.q, q)
    assert "λ = 0.5: applies from the next step" in text(w.panels.status.value)
    w.method = "dyna-q"
    w._ui.rules.planning_steps.value = 30
    assert w.simulation.learner.planning_steps == 30
    assert "plan = 30" in text(w.panels.status.value)


def test_a_parameter_the_rule_does_not_use_is_kept_for_the_rules_that_do(maze):
    w = maze(method="q-learning")
    w.lam = 0.3
    assert "kept for Sarsa(λ)" in text(w.panels.status.value)
    w.method = "sarsa-lambda"  # a new learner, with the λ chosen before
    assert w.simulation.learner.lam == 0.3


def test_a_new_n_waits_for_the_next_episode_and_says_so(maze):
    w = maze(method="n-step-sarsa", n_step=4)
    w.step()
    w.step()
    w.n_step = 2
    assert "applies from the next episode" in text(w.panels.status.value)
    assert w.simulation.learner.n_step == 2


@pytest.mark.parametrize(
    ("method", "params"),
    [
        ("n-step-sarsa", {"n_step": 6}),
        ("sarsa-lambda", {"lam": 0.5}),
        ("dyna-q", {"planning_steps": 7}),
        ("dyna-q+", {"planning_steps": 3, "kappa": 0.01}),
    ],
)
def test_the_rule_and_its_parameters_are_saved_and_loaded(maze, tmp_path, method, params):
    w = maze(method=method, **params)
    for _ in range(25):
        w.step()
    path = tmp_path / "run.json"
    w.save(path)
    loaded = qw.QLearningWidget.load(path)
    try:
        assert loaded.method == method
        assert {name: getattr(loaded, name) for name in params} == params
        assert {name: getattr(loaded._ui.rules, name).value for name in params} == params
        assert shown(loaded) == set(beyond.uses(method))
        mine, theirs = w.simulation.learner, loaded.simulation.learner
        assert np.array_equal(mine.q, theirs.q) and np.array_equal(mine.traces, theirs.traces)
        assert mine.waiting_moves == theirs.waiting_moves and mine.model == theirs.model
    finally:
        loaded.close()


# -- the panels ------------------------------------------------------------------------------


def test_a_sarsa_lambda_step_says_how_many_pairs_its_delta_moved(maze):
    w = maze(method="sarsa-lambda", lam=0.9)
    for _ in range(12):
        record = w.step()
    update = record.update
    assert update.pairs_updated > 1
    shown_text = text(w.panels.update.value)
    delta = panels.number(update.td_error)
    assert f"δ = {delta} applied to {update.pairs_updated} pairs (largest trace 1.0)" in shown_text
    assert "Sarsa(λ)" in text(w.panels.formula.value)


def test_a_dyna_step_says_how_many_planning_updates_and_the_largest_change(maze):
    w = maze(method="dyna-q", planning_steps=50, alpha=0.5)
    w.train(2)  # a model with the goal in it, so planning moves values
    record = w.step()
    planning = record.planning
    assert planning.updates == 50 and planning.largest_change > 0
    at = planning.largest_at
    x, y = w.world.position(planning.states[at])
    expected = (
        f"50 planning updates, largest change {panels.number(planning.largest_change)} at ({x},{y})"
    )
    assert expected in text(w.panels.update.value)
    assert "outlined: the pairs planned from in the last step" in text(w.panels.formula.value)
    w.planning_steps = 0
    w.step()
    assert "no planning updates" in text(w.panels.update.value)


def test_planning_that_changed_nothing_says_so(maze):
    w = maze(method="dyna-q", planning_steps=5)
    record = w.step()  # nothing valued yet: every target is 0
    assert record.planning.updates == 5 and record.planning.largest_change == 0
    assert "5 planning updates, none changed Q" in text(w.panels.update.value)


def test_n_step_sarsa_says_which_earlier_steps_pair_it_updates(maze):
    w = maze(method="n-step-sarsa", n_step=3)
    first = w.step()
    assert first.update is None
    said = text(w.panels.update.value)
    assert "no update yet. 1 move waits for its return" in said
    assert "after 2 more rewards" in said
    assert "Q waits" in text(w.panels.log.value)
    w.step()
    third = w.step()
    assert third.update.horizon == 3 and third.update.state == first.state
    x, y = first.position
    said = text(w.panels.update.value)
    assert f"Step 1's pair ({x},{y})" in said and "taken 2 steps ago" in said
    assert panels.number(third.update.target) in said


def test_at_an_episodes_end_n_step_sarsa_lists_every_shortened_return(maze):
    w = maze(method="n-step-sarsa", n_step=5, max_steps=3)
    for _ in range(3):
        record = w.step()
    assert record.truncated and len(record.updates) == 3
    said = text(w.panels.update.value)
    assert "the 3 waiting pairs are updated with shortened returns" in said
    assert all(f"Step {k}'s pair" in said for k in (1, 2, 3))


def test_every_rule_shows_its_panels_after_every_kind_of_step(maze):
    for method in BEYOND_ONE_STEP:
        w = maze(method=method, max_steps=6)
        for _ in range(8):  # through an episode's end
            w.step()
        w.sweep()
        assert "Q-update calculation" in text(w.panels.update.value)


# -- the traces view ---------------------------------------------------------------------------


def test_the_traces_view_shows_each_arrows_eligibility(maze):
    w = maze(method="sarsa-lambda", lam=0.9, view="traces")
    for _ in range(10):
        record = w.step()
    learner = w.simulation.learner
    picture = w._picture()
    assert np.array_equal(picture.values, learner.traces)
    assert learner.active_traces > 1 and np.count_nonzero(picture.values) == learner.active_traces
    colours = picture.colour(picture.values, picture.scale)
    dark = colours[picture.values == 0]
    lit = colours[picture.values > 0]
    assert (dark == dark[0]).all()  # no trace: one dark colour
    assert (lit.astype(int).sum(axis=1) > dark[0].astype(int).sum() + 60).all()
    # The pair just taken had trace 1 for the update, and has faded once since.
    newest = picture.values[record.state, record.action]
    assert newest == pytest.approx(learner.gamma * learner.lam) and newest == picture.values.max()
    brightest = colours[record.state, record.action].astype(int).sum()
    assert brightest == lit.astype(int).sum(axis=1).max()
    assert f"{learner.active_traces} pairs with a trace" in text(w.panels.note.value)
    assert "eligibility trace" in text(w.panels.legend.value)


@pytest.mark.parametrize("method", ["q-learning", "n-step-sarsa", "dyna-q"])
def test_a_rule_without_traces_says_so_instead_of_painting_zeros_silently(maze, method):
    w = maze(method=method, view="traces")
    for _ in range(5):
        w.step()
    assert not w._picture().values.any()
    name = ALL_METHODS[method]
    assert f"{name} keeps no eligibility traces" in text(w.panels.note.value)
    assert f"No traces: {name} has none" in text(w.panels.legend.value)


def test_the_traces_view_is_in_the_view_menu(widget):
    assert "traces" in views.VIEWS
    assert ("traces (eligibility)", "traces") in widget._ui.view.options


# -- Dyna's planning on the grid ---------------------------------------------------------------


def test_the_pairs_dyna_planned_from_are_outlined_for_that_frame(maze, sent):
    w = maze(method="dyna-q", planning_steps=5)
    for _ in range(3):
        w.step()
    sent.clear()
    record = w.step()
    pairs = set(zip(record.planning.states, record.planning.actions, strict=True))
    view = GridView.of(w.simulation)
    assert {tuple(p) for p in view.planned.tolist()} == pairs
    assert "strokePolygons" in sent.commands()
    w.method = "q-learning"
    sent.clear()
    w.step()
    assert not len(GridView.of(w.simulation).planned)
    assert "strokePolygons" not in sent.commands()


def test_the_outlines_are_the_triangles_of_the_planned_actions(maze):
    w = maze(method="dyna-q")
    grid = w.painter.grid
    triangles = beyond.planned_triangles(grid, np.array([[5, 3], [9, 0]]))
    assert np.array_equal(triangles, grid.triangles[[5, 9], [3, 0]])


def test_after_a_sweep_or_training_nothing_flashes(maze):
    w = maze(method="dyna-q")
    w.step()
    assert len(beyond.planned_pairs(w.simulation))
    w.sweep()
    assert not len(beyond.planned_pairs(w.simulation))
    w.step()
    w.train(1)
    assert not len(beyond.planned_pairs(w.simulation))


# -- worlds that change ----------------------------------------------------------------------


def test_a_scheduled_preset_brings_its_schedule_and_counts_down(widget):
    widget.preset = "BlockingMaze"
    schedule = widget.simulation.schedule
    assert [steps for steps, _ in schedule] == [0, 1000]
    assert widget.world == schedule[0][1]
    assert "the gap in the wall moves at step 1,000, in 1,000 steps" in text(
        widget.panels.stats.value
    )
    for _ in range(3):
        widget.step()
    assert "in 997 steps" in text(widget.panels.stats.value)
    widget.preset = "Simple"
    assert widget.simulation.schedule is None and "⇄" not in widget.panels.stats.value
    widget.preset = "ShortcutMaze"
    assert "a shortcut opens in the wall at step 3,000" in text(widget.panels.stats.value)


def test_the_widget_repaints_the_new_map_when_it_changes(maze):
    w = maze(preset="BlockingMaze", method="dyna-q", planning_steps=0)
    sim, first = w.simulation, w.world
    while sim.total_steps < 999:
        sim.step()
    w.render()
    assert w.painter._shown.world is first
    record = w.step()
    assert record.world_changed and w.world is sim.schedule[1][1]
    assert w.painter._shown.world is w.world  # the grid shows the new wall
    assert "moved at step 1,000" in text(w.panels.stats.value)
    assert "map changed" in text(w.panels.log.value)


def test_the_learning_curve_marks_the_episode_in_which_the_map_changed(maze):
    w = maze(preset="BlockingMaze", method="dyna-q", planning_steps=5, alpha=0.5)
    painted = []
    paint = w.curve.paint
    w.curve.paint = lambda rewards, look, marks=(): (
        painted.append(marks),
        paint(rewards, look, marks),
    )
    sim = w.simulation
    changed_in = None
    while changed_in is None:
        record = sim.step()
        if record.world_changed:
            changed_in = record.episode
    assert beyond.change_episodes(sim) == (float(changed_in) - 0.5,)  # under way: after the last
    w.train(3)
    marks = beyond.change_episodes(sim)
    assert len(marks) == 1 and abs(marks[0] - changed_in) <= 0.5
    assert painted[-1] == marks
    geometry = panels.curve_geometry(sim.episode_rewards, w.curve.box, marks=marks)
    left, _, width, _ = w.curve.box
    assert left < geometry.marks[0] < left + width


def test_curve_marks_sit_among_the_episodes_points():
    box = (10.0, 0.0, 100.0, 50.0)
    few = panels.curve_geometry(np.arange(11.0), box, marks=(0, 5, 10, 2.5))
    assert few.marks.tolist() == [10.0, 60.0, 110.0, 35.0]
    many = panels.curve_geometry(np.arange(1000.0), box, marks=(500,))
    assert abs(float(many.marks[0]) - 60.0) < 1.5
    assert not len(panels.curve_geometry(np.arange(3.0), box).marks)


def test_reset_all_and_a_new_rule_start_the_schedule_again(maze):
    w = maze(preset="BlockingMaze", method="dyna-q", planning_steps=0)
    sim = w.simulation
    while sim.total_steps < 1000:
        sim.step()
    assert w.world is not sim.schedule[0][1]
    w.reset_all()
    assert w.world is sim.schedule[0][1] and "in 1,000 steps" in text(w.panels.stats.value)
    while sim.total_steps < 1000:
        sim.step()
    w.method = "dyna-q+"
    assert w.simulation is not sim and w.simulation.schedule == sim.schedule
    assert w.world == sim.schedule[0][1] and w.simulation.total_steps == 0


def test_a_loaded_scheduled_run_is_still_its_preset(maze, tmp_path):
    w = maze(preset="BlockingMaze", method="dyna-q", planning_steps=2)
    sim = w.simulation
    while sim.total_steps < 1005:
        sim.step()
    w.save(tmp_path / "blocking.json")
    loaded = qw.QLearningWidget.load(tmp_path / "blocking.json")
    try:
        assert loaded.preset == "BlockingMaze" and loaded.world == sim.world
        assert "moved at step 1,000" in text(loaded.panels.stats.value)
    finally:
        loaded.close()


def test_a_rule_changed_on_a_scheduled_world_holds_after_the_change(maze):
    w = maze(preset="BlockingMaze", method="q-learning")
    w.slip, w.pit_mode = 0.2, "restart"
    sim = w.simulation
    while sim.total_steps < 1000:
        sim.step()
    assert w.world is sim.schedule[1][1] and (w.world.slip, w.world.pit) == (0.2, "restart")
    w.reset_all()
    assert (w.world.slip, w.world.pit) == (0.2, "restart") and w.world == sim.schedule[0][1]
