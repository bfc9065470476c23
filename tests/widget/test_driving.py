"""Back, the timeline and manual play, from Python: what the panels, trail, log and curve show."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import qwidget as qw
from qwidget.widget.running import TRAINING

#: Episodes end within 12 steps, so 30 steps cross several episode ends (and the curve moves).
MAX_STEPS = 12
#: Simple's start is (0, 0), its goal (4, 4).
TO_THE_GOAL = ["RIGHT"] * 4 + ["DOWN"] * 4


def make(method="q-learning", slip=0.0, **kwargs) -> qw.QLearningWidget:
    w = qw.QLearningWidget(
        preset="Simple",
        seed=4,
        epsilon=0.4,
        alpha=0.5,
        method=method,
        max_steps=MAX_STEPS,
        **kwargs,
    )
    w.slip = slip
    w.simulation.reset_all()  # the slip edit was a barrier: start the history from here
    w.render()
    return w


@pytest.fixture
def painted_curve(monkeypatch):
    """Each widget's learning curve as last painted (a list of the episode rewards)."""
    painted: dict[int, np.ndarray] = {}

    def spy(w: qw.QLearningWidget) -> None:
        paint = w.curve.paint

        def recording(rewards, *look):
            painted[id(w)] = np.array(rewards, copy=True)
            paint(rewards, *look)

        monkeypatch.setattr(w.curve, "paint", recording)
        w.render(full=True)

    spy.painted = painted
    return spy


def shown(w: qw.QLearningWidget, painted=None) -> dict:
    """Everything a student reads or sees of the step shown: every panel's text, the agent,
    the trails on the grid, the Q table, ε, and the learning curve as painted."""
    sim, panels = w.simulation, w.panels
    seen = {
        name: getattr(panels, name).value
        for name in ("stats", "choice", "update", "log", "hover", "note", "legend")
    }
    seen.update(
        agent=sim.state,
        trail=tuple(sim.trail),
        last_trail=tuple(sim.last_trail),
        q=sim.learner.q.tobytes(),
        epsilon=sim.learner.epsilon,
        rewards=sim.episode_rewards.tobytes(),
        records=repr(list(sim.log)),  # all the log keeps, beyond the lines the panel shows
    )
    if painted is not None:
        seen["curve"] = painted.painted[id(w)].tobytes()
    return seen


def differences(a: dict, b: dict) -> list[str]:
    return [key for key in a if a[key] != b[key]]


# -- Back ---------------------------------------------------------------------------------


@pytest.mark.parametrize("slip", [0.0, 0.3], ids=["dry", "icy"])
@pytest.mark.parametrize("method", ["q-learning", "sarsa", "double-q"])
def test_back_shows_the_earlier_step_exactly_and_stepping_again_repeats_it(
    method, slip, painted_curve
):
    w = make(method, slip)
    painted_curve(w)
    seen = [shown(w, painted_curve)]
    steps = 64  # more than the engine's log keeps (50): going back brings old lines back
    for _ in range(steps):
        w.step()
        seen.append(shown(w, painted_curve))
    assert w.simulation.episode >= 4  # the steps crossed episode ends
    if slip:
        assert any("slipped" in s["log"] for s in seen)
    for k in (1, 5, 13, steps):
        w.back(k)
        assert differences(shown(w, painted_curve), seen[steps - k]) == [], f"back({k})"
        for _ in range(k):
            w.step()
        assert differences(shown(w, painted_curve), seen[steps]) == [], f"back({k}), {k} steps"
    w.close()


def test_back_undoes_manual_moves_and_sarsa_waiting_updates(painted_curve):
    w = make("sarsa", 0.2)
    painted_curve(w)
    plan = ["RIGHT", None, "DOWN", "DOWN", None, "LEFT", "RIGHT", None, None, "UP"] * 3
    seen = [shown(w, painted_curve)]
    for action in plan:
        w.step() if action is None else w.move(action)
        seen.append(shown(w, painted_curve))
    for k in (1, 2, 7, len(plan)):
        w.back(k)
        assert differences(shown(w, painted_curve), seen[len(plan) - k]) == []
        for action in plan[len(plan) - k :]:
            w.step() if action is None else w.move(action)
        assert differences(shown(w, painted_curve), seen[-1]) == []
    w.close()


@pytest.mark.parametrize("steps", [0, -1, 1.5, "2", None])
def test_back_refuses_a_bad_number_of_steps_and_changes_nothing(widget, steps):
    for _ in range(3):
        widget.step()
    before = shown(widget)
    with pytest.raises(ValueError, match="steps"):
        widget.back(steps)
    assert shown(widget) == before


def test_back_further_than_the_history_raises_the_engines_error(widget):
    for _ in range(4):
        widget.step()
    before = shown(widget)
    with pytest.raises(ValueError, match="cannot go back 5 steps: the history holds the last 4"):
        widget.back(5)
    assert shown(widget) == before and widget.simulation.undoable == 4


def test_the_back_button_goes_back_one_step(widget):
    seen = [shown(widget)]
    for _ in range(3):
        widget.step()
        seen.append(shown(widget))
    widget._drive.back.click()
    assert shown(widget) == seen[2]
    assert "Back 1 step" in widget.panels.status.value
    widget._drive.back.click()
    assert shown(widget) == seen[1]


def test_the_back_button_is_off_when_there_is_nothing_to_undo(widget):
    assert widget._drive.back.disabled  # a fresh widget has no history
    widget.step()
    assert not widget._drive.back.disabled
    widget.train(3)  # Train N keeps no history
    assert widget._drive.back.disabled
    before = shown(widget)
    widget._drive.back.click()  # a click that got through anyway is refused: nothing changes
    assert shown(widget) == before
    with pytest.raises(ValueError, match="there is no step to undo"):
        widget.back()  # from Python the engine's error says why
    widget.step()
    widget.reset_all()
    assert widget._drive.back.disabled


def test_back_is_off_while_running_and_while_training():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.step()
        w.run()
        await asyncio.sleep(0.05)
        assert w._drive.back.disabled and w._drive.timeline.disabled
        assert "pause to go back" in w._drive.where.value
        w.pause()
        assert not w._drive.back.disabled and not w._drive.timeline.disabled
        w._ui.episodes.value = 100_000
        w._ui.train.click()  # Train N in the background
        assert w._runner.state == TRAINING and w._drive.back.disabled
        with pytest.raises(RuntimeError, match="Train N"):
            w.back()
        w._ui.train.click()  # Stop
        await asyncio.sleep(0.05)
        w.close()

    asyncio.run(body())


def test_back_pauses_a_run_first():
    async def body():
        w = qw.QLearningWidget(seed=0, speed=10)
        w.run()
        while w.simulation.total_steps < 4:
            await asyncio.sleep(0.01)
        w.back(2)
        steps = w.simulation.total_steps
        await asyncio.sleep(0.1)
        assert not w.running and w.simulation.total_steps == steps
        w.close()

    asyncio.run(body())


# -- manual play --------------------------------------------------------------------------


def test_manual_turns_run_off_and_shows_the_arrows(widget):
    assert widget._drive.pad.layout.display == "none"
    widget._drive.manual.value = True  # the toggle
    assert widget.manual and widget._ui.run.disabled
    assert widget._drive.pad.layout.display == "flex"
    with pytest.raises(ValueError, match="manual"):
        widget.run()
    assert not widget.running
    widget._ui.run.click()  # a disabled button that got a click anyway
    assert not widget.running
    widget.manual = False
    assert not widget._ui.run.disabled and not widget._drive.manual.value
    assert widget._drive.pad.layout.display == "none"


@pytest.mark.parametrize("value", ["yes", None, 2])
def test_manual_is_true_or_false(widget, value):
    with pytest.raises(ValueError, match="manual must be True or False"):
        widget.manual = value
    assert widget.manual is False and not widget._ui.run.disabled


def test_arrow_buttons_and_move_drive_the_agent(widget):
    widget.manual = True
    start = widget.simulation.position  # Simple: the start is (0, 0), open to the right
    widget._drive.arrows["RIGHT"].click()
    assert widget.simulation.position == (start[0] + 1, start[1])
    record = widget.move(qw.Action.DOWN)
    assert record.choice.manual and record.action == qw.Action.DOWN
    widget.move("left")
    assert widget.simulation.total_steps == 3
    assert widget.simulation.log[-1].choice.manual


@pytest.mark.parametrize("action", ["NORTH", 7, -1, None, 1.5])
def test_a_bad_move_lists_the_actions_and_changes_nothing(widget, action):
    widget.manual = True
    widget.move("RIGHT")
    before = shown(widget)
    with pytest.raises(ValueError, match=r"UP \(0\), DOWN \(1\), LEFT \(2\), RIGHT \(3\)"):
        widget.move(action)
    assert shown(widget) == before and widget.simulation.total_steps == 1


def test_the_panels_say_a_move_was_the_students_and_q_learning_still_uses_max(widget):
    widget.manual = True
    record = widget.move("RIGHT")
    choice = widget.panels.choice.value
    assert "you chose RIGHT" in choice and "does not apply" in choice
    assert "rolled" not in choice and "nan" not in choice
    assert "max<sub>a'</sub> Q(s',a')" in choice  # off-policy: the target is still the max
    update = widget.panels.update.value
    assert f"<b>{record.update.new_q:.3f}</b>" in update and "max" in update
    assert "  you  Q=" in widget.panels.log.value  # the log marks the move


def test_sarsa_says_the_update_waits_for_the_next_move_then_shows_it():
    w = qw.QLearningWidget(preset="Simple", seed=0, method="sarsa", alpha=0.5)
    w.manual = True
    first = w.move("RIGHT")
    assert first.update is None
    update = w.panels.update.value
    assert "waits for your next move" in update and "(1,0)" in update
    assert "you  Q waits" in w.panels.log.value
    second = w.move("DOWN")
    made = second.previous_update
    assert made is not None and made.next_action == qw.Action.DOWN
    update = w.panels.update.value
    assert "previous move, (0,0) RIGHT →" in update
    assert f"= <b>{made.new_q:.3f}</b>" in update
    assert w.simulation.learner.q[first.state, qw.Action.RIGHT] == made.new_q != 0.0
    w.close()


def test_a_step_after_manual_moves_applies_the_waiting_update_and_says_so():
    w = qw.QLearningWidget(preset="Simple", seed=0, method="sarsa")
    w.manual = True
    w.move("RIGHT")
    w.manual = False
    record = w.step()
    assert record.previous_update is not None and record.update is not None
    update = w.panels.update.value
    assert "the waiting update of your previous move" in update
    assert "rolled" in w.panels.choice.value  # the agent chose this one
    w.close()


def test_manual_moves_do_not_decay_epsilon(widget):
    widget.decay_epsilon = True
    widget.epsilon_decay = 0.5
    widget.manual = True
    for action in TO_THE_GOAL:
        widget.move(action)
    assert widget.simulation.episode == 1 and widget.simulation.learner.epsilon == 0.3


# -- the timeline -------------------------------------------------------------------------


def test_the_timeline_scrubs_through_the_episode_and_back_to_now(widget):
    seen = [shown(widget)]
    for _ in range(8):
        widget.step()
        seen.append(shown(widget))
    assert widget.simulation.episode == 0  # one episode under way
    slider = widget._drive.timeline
    assert (slider.min, slider.max, slider.value) == (0, 8, 8) and not slider.disabled
    slider.value = 3
    assert shown(widget) == seen[3]
    assert "step 3" in widget._drive.where.value and "5 later steps" in widget._drive.where.value
    slider.value = 6
    assert shown(widget) == seen[6]
    slider.value = 8
    assert shown(widget) == seen[8] and "now" in widget._drive.where.value


def test_step_from_a_past_step_goes_on_from_it_and_drops_the_future(widget):
    seen = [shown(widget)]
    for _ in range(8):
        widget.step()
        seen.append(shown(widget))
    widget._drive.timeline.value = 2
    widget.step()  # the same random numbers: the same third step
    assert shown(widget) == seen[3]
    slider = widget._drive.timeline
    assert (slider.max, slider.value) == (3, 3)  # the later steps are gone
    assert "now" in widget._drive.where.value


def test_a_new_parameter_at_a_past_step_drops_the_future(widget):
    for _ in range(6):
        widget.step()
    widget._drive.timeline.value = 2
    widget.alpha = 0.9
    assert widget._drive.timeline.max == widget._drive.timeline.value == 2
    widget._drive.timeline.value = 0
    widget.set_cell(3, 3, "wall")  # a map edit: a barrier, the history starts afresh
    assert widget._drive.timeline.disabled and widget._drive.back.disabled


def test_the_timeline_replays_manual_moves_as_moves(widget):
    widget.manual = True
    seen = [shown(widget)]
    for action in ["RIGHT", "DOWN", "RIGHT", "UP", "LEFT"]:
        widget.move(action)
        seen.append(shown(widget))
    widget._drive.timeline.value = 1
    assert shown(widget) == seen[1]
    widget._drive.timeline.value = 5
    assert shown(widget) == seen[5]
    assert all(r.choice.manual for r in widget.simulation.log)


def test_back_keeps_the_future_for_the_timeline(widget):
    seen = [shown(widget)]
    for _ in range(5):
        widget.step()
        seen.append(shown(widget))
    widget.back(2)
    assert widget._drive.timeline.max == 5 and widget._drive.timeline.value == 3
    widget._drive.timeline.value = 5
    assert shown(widget) == seen[5]


def test_right_after_an_episode_ends_the_timeline_covers_that_episode():
    w = qw.QLearningWidget(preset="Simple", seed=0)
    w.manual = True
    for action in TO_THE_GOAL:
        w.move(action)
    assert w.simulation.episode == 1 and w.simulation.step_in_episode == 0
    assert w._drive.timeline.max == 8 and not w._drive.timeline.disabled
    w._drive.timeline.value = 5
    assert w.simulation.episode == 0 and w.simulation.step_in_episode == 5
    w.close()


def test_a_fresh_widget_has_nothing_to_scrub(widget):
    assert widget._drive.timeline.disabled and widget._drive.timeline.max == 0
    assert "episode 0 · step 0" in widget._drive.where.value


# -- any mix of them ----------------------------------------------------------------------

OPERATIONS = st.lists(
    st.one_of(
        st.just(("step",)),
        st.tuples(st.just("move"), st.sampled_from(["UP", "DOWN", "LEFT", "RIGHT"])),
        st.tuples(st.just("back"), st.integers(1, 6)),
        st.tuples(st.just("scrub"), st.integers(0, 14)),
    ),
    min_size=1,
    max_size=25,
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    method=st.sampled_from(["q-learning", "sarsa", "expected-sarsa", "double-q"]),
    slip=st.sampled_from([0.0, 0.3]),
    operations=OPERATIONS,
)
def test_any_mix_of_steps_moves_backs_and_scrubs_shows_each_step_as_it_was(
    method, slip, operations
):
    """Along the line of steps the widget is on, every position shows what it showed when
    that step was first taken: back and the slider keep the later steps, a step or a move
    from a past step replaces them."""
    w = make(method, slip)
    line = [shown(w)]  # line[p]: what the widget showed at total_steps p
    for operation in operations:
        sim, slider = w.simulation, w._drive.timeline
        if operation[0] in ("step", "move"):
            w.step() if operation[0] == "step" else w.move(operation[1])
            del line[sim.total_steps :]
            line.append(shown(w))
            assert slider.value == slider.max  # the future is gone
        elif operation[0] == "back":
            if operation[1] > sim.undoable:
                with pytest.raises(ValueError, match="cannot go back"):
                    w.back(operation[1])
            else:
                w.back(operation[1])
        elif not slider.disabled:
            slider.value = min(operation[1], slider.max)
        assert differences(shown(w), line[w.simulation.total_steps]) == []
    w.close()
