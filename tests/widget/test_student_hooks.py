"""The student's own update rule and ε-greedy driving the widget (no browser).

The solutions here are the tests' own (none lives in the package or the lessons).
"""

from __future__ import annotations

import numpy as np
import pytest

import qwidget as qw
from qwidget.engine.student import StudentCodeError, StudentLearner
from qwidget.widget import InvalidValue
from qwidget.widget.student_rules import StudentUpdate

from .test_app import press
from .test_panels import text
from .test_running import scenario, until


def q_update(q, s, a, r, s_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * np.max(q[s_next])
    return q[s, a] + alpha * (target - q[s, a])


def q_update_in_place(q, s, a, r, s_next, terminated, alpha, gamma):
    q[s, a] += alpha * (r + gamma * (1 - terminated) * q[s_next].max() - q[s, a])


def min_instead_of_max(q, s, a, r, s_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * np.min(q[s_next])
    return q[s, a] + alpha * (target - q[s, a])


def sarsa_update(q, s, a, r, s_next, a_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * q[s_next, a_next]
    return q[s, a] + alpha * (target - q[s, a])


def epsilon_greedy(q_row, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q_row)))
    best = np.flatnonzero(q_row == q_row.max())
    return int(rng.choice(best))


def crashes(q, s, a, r, s_next, terminated, alpha, gamma):
    if s_next >= 0:
        return 1 / len([])
    return 0.0


def infinite(q, s, a, r, s_next, terminated, alpha, gamma):
    return float("inf")


@pytest.fixture
def cliff():
    w = qw.QLearningWidget(preset="Cliff", seed=0)
    yield w
    w.close()


def test_a_correct_update_learns_what_the_rule_learns(cliff):
    twin = qw.QLearningWidget(preset="Cliff", seed=0)
    cliff.update = q_update
    assert isinstance(cliff.simulation.learner, StudentLearner)
    cliff.train(30)
    twin.train(30)
    np.testing.assert_allclose(cliff.simulation.learner.q, twin.simulation.learner.q, atol=1e-9)
    assert cliff.simulation.learner.differences == 0
    record = cliff.step()
    assert isinstance(record.update, StudentUpdate) and not record.update.differs
    assert "✓ the same as the rule" in text(cliff.panels.update.value)
    assert "differed from the rule in 0 of" in text(cliff.panels.log.value)
    twin.close()


def test_the_constructor_takes_the_students_functions():
    w = qw.QLearningWidget(preset="Cliff", seed=0, update=q_update_in_place, choose=epsilon_greedy)
    assert w.update is q_update_in_place and w.choose is epsilon_greedy
    w.train(5)
    assert w.simulation.learner.differences == 0 and w.simulation.episode == 5
    w.close()


def test_a_wrong_update_drives_q_and_the_panels_say_where_it_differs(cliff):
    cliff.update = min_instead_of_max
    cliff.train(5)
    record = cliff.step()
    update = record.update
    assert cliff.simulation.learner.q[record.state, record.action] == update.new_q
    assert update.differs and update.new_q != update.rule_q
    panel = text(cliff.panels.update.value)
    side = "lower" if update.new_q < update.rule_q else "higher"
    assert f"✗ differs: yours is {abs(update.new_q - update.rule_q):.3f} {side}" in panel
    assert f"new Q(s,a) = {update.new_q:.3f}" in panel
    assert f"the rule's: {update.rule_q:.3f}" in panel
    assert "qw-student-differs" in cliff.panels.update.value  # the colour, beside the words
    learner = cliff.simulation.learner
    log = text(cliff.panels.log.value)
    assert f"differed from the rule in {learner.differences} of {learner.updates} steps" in log
    assert learner.differences > 0 and "≠ rule" in log


def test_none_brings_the_built_in_rule_back_and_keeps_q(cliff):
    cliff.update = min_instead_of_max
    cliff.train(3)
    q = cliff.simulation.learner.q.copy()
    cliff.update = None
    assert type(cliff.simulation.learner) is qw.QLearner
    assert np.array_equal(cliff.simulation.learner.q, q)
    record = cliff.step()
    assert not isinstance(record.update, StudentUpdate)
    assert "Your update" not in text(cliff.panels.update.value)


@pytest.mark.parametrize("fn", [crashes, infinite])
def test_a_failing_update_undoes_the_step_and_shows_why(cliff, fn):
    cliff.train(3)
    sim = cliff.simulation
    before = (sim.learner.q.copy(), sim.total_steps, sim.state, sim.episode_reward, sim.last)
    cliff.update = fn
    with pytest.raises(StudentCodeError):
        cliff.step()
    assert np.array_equal(sim.learner.q, before[0])
    assert (sim.total_steps, sim.state, sim.episode_reward, sim.last) == before[1:]
    html = cliff.panels.update.value
    assert "qw-student-error" in html and "The step was undone" in html
    assert "paused" in text(cliff.panels.status.value).lower()
    if fn is crashes:
        assert "ZeroDivisionError: division by zero" in html
        assert "of crashes: return 1 / len([])" in html  # the student's line
    else:
        assert "not finite" in html
    assert cliff.errors.text == ""  # shown in the panel, not as a traceback


def test_the_students_code_is_escaped_in_the_panel(cliff):
    def shouts(q, s, a, r, s_next, terminated, alpha, gamma):
        raise ValueError("<b>bold</b> & more")

    cliff.update = shouts
    with pytest.raises(StudentCodeError):
        cliff.step()
    html = cliff.panels.update.value
    assert "&lt;b&gt;bold&lt;/b&gt; &amp; more" in html and "<b>bold</b>" not in html
    assert "raise ValueError(&quot;&lt;b&gt;bold&lt;/b&gt; &amp; more&quot;)" in html


def test_a_failure_in_training_keeps_q_and_stops(cliff):
    calls = []

    def fails_later(q, s, a, r, s_next, terminated, alpha, gamma):
        calls.append(s)
        if len(calls) > 40:
            raise RuntimeError("tired")
        return q_update(q, s, a, r, s_next, terminated, alpha, gamma)

    cliff.update = fails_later
    with pytest.raises(StudentCodeError, match="tired"):
        cliff.train(50)
    sim = cliff.simulation
    assert sim.total_steps == 40  # the 41st step was undone
    assert "RuntimeError: tired" in cliff.panels.update.value


def test_a_working_step_after_a_fix_clears_the_problem(cliff):
    cliff.update = infinite
    with pytest.raises(StudentCodeError):
        cliff.step()
    cliff.update = q_update
    cliff.step()
    assert "qw-student-error" not in cliff.panels.update.value


def test_the_step_button_shows_the_problem_without_a_traceback(cliff):
    cliff.update = crashes
    press(cliff._ui.step)
    assert "ZeroDivisionError" in cliff.panels.update.value
    assert cliff.simulation.total_steps == 0
    assert cliff.errors.text == ""


def test_a_students_epsilon_greedy_chooses_and_its_errors_show(cliff):
    picks = []

    def always_right(q_row, epsilon, rng):
        picks.append(epsilon)
        return 3

    cliff.choose = always_right
    record = cliff.step()
    assert record.action == 3 and picks == [cliff.simulation.learner.epsilon]
    shown = text(cliff.panels.choice.value)
    assert "your ε-greedy (ε = 0.300 ) chose RIGHT →" in shown and "nan" not in shown
    assert ("not a best action" in shown) == record.choice.explored

    def float_action(q_row, epsilon, rng):
        return 2.0

    cliff.choose = float_action
    with pytest.raises(StudentCodeError, match="ε-greedy"):
        cliff.step()
    assert "Your ε-greedy" in cliff.panels.update.value


def test_sarsa_takes_sarsas_signature():
    w = qw.QLearningWidget(preset="Cliff", seed=0, method="sarsa", update=sarsa_update)
    twin = qw.QLearningWidget(preset="Cliff", seed=0, method="sarsa")
    w.train(20)
    twin.train(20)
    np.testing.assert_allclose(w.simulation.learner.q, twin.simulation.learner.q, atol=1e-9)
    with pytest.raises(InvalidValue, match=r"update must take 9 arguments, as Sarsa's update"):
        w.update = q_update
    assert w.update is sarsa_update
    w.close()
    twin.close()


def test_a_method_without_a_student_version_is_refused_or_set_aside(cliff):
    cliff.method = "double-q"
    with pytest.raises(InvalidValue, match="update= needs one of Q-learning"):
        cliff.update = q_update
    cliff.method = "q-learning"
    cliff.update = q_update
    cliff.method = "double-q"  # the rule stays for when a method can use it
    assert type(cliff.simulation.learner) is qw.QLearner and cliff.update is q_update
    assert "no student version: the built-in rule learns" in text(cliff.panels.update.value)
    cliff.method = "expected-sarsa"
    assert "Careful: update must take 9 arguments" in text(cliff.panels.update.value)
    with pytest.raises(StudentCodeError, match="TypeError"):
        cliff.step()


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("q_update", "update must be a function or None, got 'q_update'"),
        (lambda q, s: 0, r"update must take 8 arguments, as Q-learning's update does"),
    ],
)
def test_bad_functions_are_refused_and_the_old_one_stays(cliff, value, message):
    cliff.update = q_update
    with pytest.raises(InvalidValue, match=message):
        cliff.update = value
    assert cliff.update is q_update


def test_a_new_map_or_reset_all_keeps_the_students_rule(cliff):
    cliff.update = min_instead_of_max
    cliff.train(2)
    cliff.reset_all()
    assert cliff.simulation.learner.differences == 0
    cliff.preset = "Simple"
    assert isinstance(cliff.simulation.learner, StudentLearner)
    assert cliff.step().update.differs in (True, False)
    assert cliff.simulation.learner.student_update is min_instead_of_max


def test_a_failing_update_pauses_a_run_and_a_training():
    async def body():
        calls = []

        def fails_later(q, s, a, r, s_next, terminated, alpha, gamma):
            calls.append(s)
            if len(calls) > 30:
                raise RuntimeError("tired")
            return q_update(q, s, a, r, s_next, terminated, alpha, gamma)

        w = qw.QLearningWidget(preset="Cliff", seed=0, speed=0, update=fails_later)
        w.run()
        await until(lambda: not w.running)
        assert w.simulation.total_steps == 30 and "RuntimeError: tired" in w.panels.update.value
        assert w._ui.run.description == "▶ Run" and w.errors.text == ""
        calls.clear()
        w._ui.episodes.value = 50
        press(w._ui.train)
        await until(lambda: w._runner.state == "idle")
        assert w.simulation.total_steps == 60 and "RuntimeError: tired" in w.panels.update.value
        assert w.errors.text == ""
        w.close()

    scenario(body)


def expected_sarsa_update(q, s, a, r, s_next, terminated, alpha, gamma, epsilon):
    row = q[s_next]
    best = row == row.max()
    probabilities = epsilon / len(row) + (1 - epsilon) * best / best.sum()
    target = r if terminated else r + gamma * probabilities @ row
    return q[s, a] + alpha * (target - q[s, a])


def test_expected_sarsa_takes_its_signature_with_epsilon_last():
    w = qw.QLearningWidget(preset="Cliff", seed=3, method="expected-sarsa")
    twin = qw.QLearningWidget(preset="Cliff", seed=3, method="expected-sarsa")
    w.update = expected_sarsa_update
    w.train(15)
    twin.train(15)
    np.testing.assert_allclose(w.simulation.learner.q, twin.simulation.learner.q, atol=1e-9)
    assert w.simulation.learner.differences == 0
    w.close()
    twin.close()
