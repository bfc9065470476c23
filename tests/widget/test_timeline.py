"""The timeline on a bare Simulation: back, forward, and a future that no longer fits."""

from __future__ import annotations

import pytest

import qwidget as qw
from qwidget.widget.timeline import Timeline


def simulation(method="q-learning", slip=0.2) -> qw.Simulation:
    world = qw.presets.load("Simple").replace(slip=slip)
    learner = qw.QLearner(world.n_states, alpha=0.5, epsilon=0.4, method=method, seed=2)
    return qw.Simulation(world, learner, max_steps=10)


def state(sim: qw.Simulation) -> str:
    return repr(sim.to_dict()) + repr(list(sim.log))


@pytest.mark.parametrize("method", ["q-learning", "sarsa", "expected-sarsa", "double-q"])
def test_going_back_and_forward_again_gives_the_same_simulation(method):
    sim, timeline = simulation(method), Timeline()
    for _ in range(6):
        sim.step()
    sim.move("RIGHT")
    sim.move("DOWN")
    seen = state(sim)
    now = sim.total_steps
    timeline.go_to(sim, now - 5)
    assert sim.total_steps == now - 5
    span = timeline.span(sim)
    assert (span.now, span.last, span.ahead) == (now - 5, now, 5)
    timeline.go_to(sim, now)
    assert state(sim) == seen and timeline.span(sim).ahead == 0


def test_the_span_is_the_episode_under_way_or_the_one_just_ended():
    sim, timeline = simulation(slip=0.0), Timeline()
    assert timeline.span(sim) == timeline.span(sim).__class__(0, 0, 0)
    while sim.episode == 0:
        sim.step()
    length = sim.episode_lengths[-1]
    assert timeline.span(sim).first == sim.total_steps - length  # just ended: that episode
    sim.step()
    sim.step()
    assert timeline.span(sim).first == sim.total_steps - 2  # under way: this one


def test_positions_outside_the_span_are_clamped():
    sim, timeline = simulation(), Timeline()
    for _ in range(4):
        sim.step()
    timeline.go_to(sim, -100)
    assert sim.total_steps == timeline.span(sim).first
    timeline.go_to(sim, 10**6)
    assert sim.total_steps == timeline.span(sim).last == 4


@pytest.mark.parametrize(
    "change",
    [
        lambda sim: sim.step(),
        lambda sim: sim.learner.set_params(alpha=0.9),
        lambda sim: sim.toggle_cell(3, 3, "wall"),
        lambda sim: sim.reset_agent(),
        lambda sim: sim.sweep(),
    ],
    ids=["step", "alpha", "edit", "reset-agent", "sweep"],
)
def test_anything_else_that_changes_the_simulation_drops_the_future(change):
    sim, timeline = simulation(), Timeline()
    for _ in range(5):
        sim.step()
    timeline.back(sim, 3)
    change(sim)
    span = timeline.span(sim)
    assert span.ahead == 0 and span.last == sim.total_steps
    assert timeline.forward(sim, 3) == 0


def test_back_too_far_raises_the_engines_error_and_keeps_everything():
    sim, timeline = simulation(), Timeline()
    for _ in range(3):
        sim.step()
    seen = state(sim)
    with pytest.raises(ValueError, match="the history holds the last 3 steps"):
        timeline.back(sim, 4)
    with pytest.raises(ValueError, match="steps"):
        timeline.back(sim, 0)
    assert state(sim) == seen and timeline.span(sim).ahead == 0
