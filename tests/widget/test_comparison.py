"""ComparisonWidget without a browser: shared controls, one grid and one line per method."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

import qwidget as qw
from qwidget.engine.comparison import Comparison
from qwidget.widget.comparison_curve import comparison_geometry, smoothed
from qwidget.widget.traits import InvalidValue


@pytest.fixture
def cliff():
    w = qw.ComparisonWidget(
        methods=("q-learning", "sarsa"), preset="CliffWalking", seed=0, alpha=0.5, gamma=1.0
    )
    yield w
    w.close()


def test_it_is_exported_lazily_and_is_one_widget(cliff):
    import ipywidgets

    assert qw.ComparisonWidget is qw.widget.ComparisonWidget
    assert isinstance(cliff, ipywidgets.VBox)
    assert not isinstance(cliff, qw.QLearningWidget)
    assert len(cliff.painters) == 2 and len(cliff.simulations) == 2
    assert [sim.learner.method for sim in cliff.simulations] == ["q-learning", "sarsa"]
    assert {sim.learner.seed for sim in cliff.simulations} == {0}
    assert "Q-learning vs Sarsa" in cliff.children[1].children[0].value
    # The status line speaks of what this widget does: it has no map editing.
    assert "every agent at once" in cliff._status.value and "edit" not in cliff._status.value


def test_one_step_moves_every_agent_with_the_same_roll(cliff):
    records = cliff.step()
    assert len(records) == 2
    assert records[0].choice.roll == records[1].choice.roll
    assert all(sim.total_steps == 1 for sim in cliff.simulations)
    assert all("Step" in stats.value for stats in cliff._stats)


def test_the_step_button_steps_both(cliff):
    cliff._ui.step.click()
    cliff._ui.step.click()
    assert [sim.total_steps for sim in cliff.simulations] == [2, 2]


def test_the_sliders_and_traits_reach_every_learner(cliff):
    cliff._ui.alpha.value = 0.25
    assert cliff.alpha == 0.25
    assert [sim.learner.alpha for sim in cliff.simulations] == [0.25, 0.25]
    cliff.epsilon = 0.3
    assert cliff._ui.epsilon.value == 0.3
    assert [sim.learner.epsilon for sim in cliff.simulations] == [0.3, 0.3]
    cliff.gamma = 0.9
    assert [sim.learner.gamma for sim in cliff.simulations] == [0.9, 0.9]


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("alpha", 0.0, r"alpha must be in \(0, 1\], got 0.0"),
        ("epsilon", 1.5, r"epsilon must be in \[0, 1\], got 1.5"),
        ("speed", -5, "speed"),
        ("preset", "Nowhere", "Nowhere.*one of: Simple"),
    ],
)
def test_bad_trait_values_are_refused_and_change_nothing(cliff, name, value, message):
    before = getattr(cliff, name)
    with pytest.raises(InvalidValue, match=message):
        setattr(cliff, name, value)
    assert getattr(cliff, name) == before
    assert cliff.simulations[0].learner.alpha == 0.5


def test_bad_arguments_are_refused():
    with pytest.raises(InvalidValue, match="2 to 4 methods, got 1"):
        qw.ComparisonWidget(methods=("sarsa",))
    with pytest.raises(InvalidValue, match="each method may appear once"):
        qw.ComparisonWidget(methods=("sarsa", "sarsa"))
    with pytest.raises(InvalidValue, match="alpha must be in"):
        qw.ComparisonWidget(alpha=2)
    with pytest.raises(InvalidValue, match="repeat_runs must be a positive integer"):
        qw.ComparisonWidget(repeat_runs=0)


def test_train_trains_every_method_and_draws_a_line_each(cliff):
    rewards = cliff.train(30)
    assert rewards.shape == (2, 30)
    assert [sim.episode for sim in cliff.simulations] == [30, 30]
    summary = cliff._summary.value
    assert "Q-learning" in summary and "Sarsa" in summary
    assert summary.count("mean reward over the last 30 episodes") == 2
    assert "greedy path" in summary
    lines = comparison_geometry([sim.episode_rewards for sim in cliff.simulations], cliff.curve.box)
    assert [len(line) for line in lines.live] == [30, 30]


def test_the_summary_states_each_mean_and_greedy_path_length(cliff):
    cliff.train(200)
    routes = cliff.comparison.routes()
    means = cliff.comparison.last_rewards()
    summary = cliff._summary.value
    for route, mean in zip(routes, means, strict=True):
        assert f"{mean:.1f}".replace("-", "−") in summary
        assert f"greedy path {route.length} moves" in summary


def test_repeat_shows_counts_and_a_band(cliff):
    result = cliff.repeat(runs=4, episodes=60)
    assert cliff.last_repeat is result
    text = cliff._repeat_line.value
    assert "4 runs × 60 episodes" in text
    assert "of 4 Q-learning runs" in text and "of 4 Sarsa runs" in text
    assert "α 0.5, γ 1, ε 0.1" in text
    assert all(sim.total_steps == 0 for sim in cliff.simulations)  # the live runs are untouched
    lines = comparison_geometry([], cliff.curve.box, result.mean_curve, result.band)
    assert [len(band) for band in lines.bands] == [120, 120]
    cliff.reset_all()
    assert cliff.last_repeat is None and "One run proves nothing" in cliff._repeat_line.value


def test_the_repeat_button_uses_its_boxes(cliff):
    cliff._ui.runs.value = 3
    cliff._ui.repeat_episodes.value = 20
    cliff._ui.repeat.click()
    assert cliff.last_repeat.runs == 3 and cliff.last_repeat.episodes == 20


def test_repeat_refuses_rules_beyond_one_step():
    w = qw.ComparisonWidget(methods=("q-learning", "dyna-q"), preset="Simple")
    try:
        w.step()  # live they work
        status = w._status.value
        with pytest.raises(InvalidValue, match="one-step rules.*not dyna-q"):
            w.repeat(runs=2, episodes=5)
        assert w.last_repeat is None and w._status.value == status  # nothing changed
    finally:
        w.close()


def test_reset_all_replays_the_same_runs(cliff):
    first = cliff.train(20)
    cliff.reset_all()
    assert all(sim.episode == 0 for sim in cliff.simulations)
    np.testing.assert_array_equal(cliff.train(20), first)


def test_a_new_preset_starts_every_method_afresh_on_its_map(cliff):
    cliff.train(5)
    cliff.preset = "Cliff"
    assert cliff.world.rows == 5 and cliff.world.cols == 5
    assert all(sim.episode == 0 and sim.world is cliff.world for sim in cliff.simulations)
    assert cliff.simulations[0].learner.alpha == 0.5
    assert all(p.canvas.width == cliff.painters[0].canvas.width for p in cliff.painters)


def test_four_methods_get_four_grids():
    methods = ("q-learning", "sarsa", "expected-sarsa", "double-q")
    w = qw.ComparisonWidget(methods=methods, preset="Simple")
    try:
        assert len(w.painters) == 4
        grids = w.children[3]
        assert [len(row.children) for row in grids.children] == [2, 2]  # two rows of two
        assert w.methods == methods
        records = w.step()
        assert len({record.choice.roll for record in records}) == 1
    finally:
        w.close()


def test_save_and_load_continue_exactly(cliff, tmp_path):
    cliff.epsilon = 0.2
    cliff.train(10)
    cliff.step()
    path = tmp_path / "cliff.json"
    cliff.save(path)
    again = qw.ComparisonWidget.load(path)
    try:
        assert again.methods == cliff.methods and again.epsilon == 0.2 and again.alpha == 0.5
        assert [s.episode for s in again.simulations] == [s.episode for s in cliff.simulations]
        assert [r.choice for r in again.step()] == [r.choice for r in cliff.step()]
    finally:
        again.close()
    path.write_text("{}")
    with pytest.raises(ValueError, match="not a qwidget comparison"):
        qw.ComparisonWidget.load(path)


def test_a_given_comparison_sets_the_traits():
    comparison = Comparison(qw.presets.load("Walls"), ("sarsa", "expected-sarsa"), alpha=0.3)
    w = qw.ComparisonWidget(comparison=comparison)
    try:
        assert w.comparison is comparison and w.preset == "Walls" and w.alpha == 0.3
    finally:
        w.close()


def test_run_and_pause_go_through_the_runner(cliff):
    async def scenario():
        cliff.speed = 0
        cliff.run()
        assert cliff.running and cliff._ui.run.description == "▮▮ Pause"
        for _ in range(20):
            await asyncio.sleep(0.02)
            if all(sim.total_steps > 0 for sim in cliff.simulations):
                break
        cliff.pause()

    asyncio.run(scenario())
    assert not cliff.running
    steps = [sim.total_steps for sim in cliff.simulations]
    assert steps[0] == steps[1] > 0


def test_run_outside_an_event_loop_says_what_to_do(cliff):
    with pytest.raises(RuntimeError, match="step\\(\\) or train\\(\\)"):
        cliff.run()
    assert not cliff.running


def test_smoothing_and_the_range_of_the_curve():
    np.testing.assert_allclose(smoothed(np.array([0.0, 2.0, 4.0]), 2), [0.0, 1.0, 3.0])
    early = np.concatenate([[-5000.0], np.full(50, -20.0)])
    lines = comparison_geometry([early], (0.0, 0.0, 100.0, 100.0), window=10)
    # The first episodes' huge losses do not set the range: the rest stays readable.
    assert lines.low > -1000
    assert lines.live[0][:, 1].max() <= 100.0  # clipped onto the box


def test_bad_repeat_arguments_change_nothing(cliff):
    cliff.repeat(runs=2, episodes=10)
    kept = cliff.last_repeat
    for runs, episodes, message in ((0, 10, "runs must be"), (2, 1.5, "episodes must be")):
        with pytest.raises(InvalidValue, match=message):
            cliff.repeat(runs=runs, episodes=episodes)
        assert cliff.last_repeat is kept


def test_hovering_one_grid_reads_that_cell_in_every_grid(cliff):
    cliff.train(50)
    size = cliff.painters[0].grid.cell_size
    cliff._mice[1]._mouse_move(3.5 * size, 2.5 * size)  # cell (3, 2) of Sarsa's grid
    state = cliff.world.state_of(3, 2)
    for sim, hover in zip(cliff.simulations, cliff._hovers, strict=True):
        assert hover.value.startswith("<b>Cell (3,2)</b>")
        assert qw.widget.panels.number(sim.learner.q[state, 0], 2) in hover.value
    assert cliff._hovers[0].value != cliff._hovers[1].value  # each method's own numbers
    cliff._mice[1]._mouse_out()
    assert all("Hover over a cell" in hover.value for hover in cliff._hovers)
    cliff._mice[0]._mouse_down(3.5 * size, 2.5 * size)  # a press edits nothing
    assert cliff.world == qw.presets.load("CliffWalking")
