"""The graders of lessons 11-13: TD(0) prediction, the n-step return, policy evaluation.

A right function passes in every style (returned, written in place, a whole new table); each
known mistake fails and is named; an untouched stub is only told to be written; with points=
the graders raise for nbgrader and return the points; each student's cases are their own.
"""

import numpy as np
import pytest

from qwidget import lessons
from qwidget.lessons import grade
from qwidget.lessons.grading import targets

# -- TD(0) prediction ------------------------------------------------------------------------


def td_returning(v, s, r, s_next, terminated, alpha, gamma):
    target = r if terminated else r + gamma * v[s_next]
    return v[s] + alpha * (target - v[s])


def td_in_place(v, s, r, s_next, terminated, alpha, gamma):
    v[s] += alpha * ((r if terminated else r + gamma * v[s_next]) - v[s])


def td_new_table(v, s, r, s_next, terminated, alpha, gamma):
    new = v.copy()
    td_in_place(new, s, r, s_next, terminated, alpha, gamma)
    return new


def td_past_the_end(v, s, r, s_next, terminated, alpha, gamma):
    return v[s] + alpha * (r + gamma * v[s_next] - v[s])


def td_target(v, s, r, s_next, terminated, alpha, gamma):
    return r if terminated else r + gamma * v[s_next]


def td_no_gamma(v, s, r, s_next, terminated, alpha, gamma):
    return v[s] + alpha * ((r if terminated else r + v[s_next]) - v[s])


def td_from_s(v, s, r, s_next, terminated, alpha, gamma):
    return v[s] + alpha * ((r if terminated else r + gamma * v[s]) - v[s])


def td_writes_neighbour(v, s, r, s_next, terminated, alpha, gamma):
    v[s_next] = 0.0
    return td_returning(v, s, r, s_next, terminated, alpha, gamma)


def td_stub(v, s, r, s_next, terminated, alpha, gamma):
    raise NotImplementedError


# -- the n-step return -----------------------------------------------------------------------


def g_right(rewards, bootstrap, gamma, terminated):
    total = sum(gamma**k * r for k, r in enumerate(rewards))
    return total if terminated else total + gamma ** len(rewards) * bootstrap


def g_backwards(rewards, bootstrap, gamma, terminated):
    """The recursive form, from the end: G = R + γ G'."""
    total = 0.0 if terminated else bootstrap
    for r in reversed(rewards):
        total = r + gamma * total
    return total


def g_past_the_end(rewards, bootstrap, gamma, terminated):
    return sum(gamma**k * r for k, r in enumerate(rewards)) + gamma ** len(rewards) * bootstrap


def g_first_discounted(rewards, bootstrap, gamma, terminated):
    return gamma * g_right(rewards, bootstrap, gamma, terminated)


def g_short_bootstrap(rewards, bootstrap, gamma, terminated):
    total = sum(gamma**k * r for k, r in enumerate(rewards))
    return total if terminated else total + gamma ** (len(rewards) - 1) * bootstrap


def g_undiscounted(rewards, bootstrap, gamma, terminated):
    return sum(rewards) + (0 if terminated else bootstrap)


def g_words(rewards, bootstrap, gamma, terminated):
    return "about ten"


# -- policy evaluation -----------------------------------------------------------------------


def sweeps(world, policy, gamma, look=None, once=False):
    q = np.zeros((world.n_states, 4))
    for _ in range(5000):
        new = np.zeros_like(q)
        for s in range(world.n_states):
            for a in range(4):
                for p, s2, r, done in world.outcomes(s, a):
                    ahead = q[s2].max() if look == "max" else q[s2, policy[s2]]
                    new[s, a] += p * (r + (0.0 if done else gamma * ahead))
        change, q = np.max(np.abs(new - q)), new
        if once or change < 1e-10:
            break
    return q


def evaluation_right(world, policy, gamma):
    return sweeps(world, policy, gamma)


def evaluation_with_max(world, policy, gamma):
    return sweeps(world, policy, gamma, look="max")


def evaluation_one_sweep(world, policy, gamma):
    return sweeps(world, policy, gamma, once=True)


def evaluation_values(world, policy, gamma):
    return sweeps(world, policy, gamma).max(axis=1)  # V, not Q


@pytest.mark.parametrize(
    ("check", "fn"),
    [
        (grade.td_prediction, td_returning),
        (grade.td_prediction, td_in_place),
        (grade.td_prediction, td_new_table),
        (grade.n_step_return, g_right),
        (grade.n_step_return, g_backwards),
        (grade.policy_evaluation, evaluation_right),
    ],
    ids=lambda x: getattr(x, "__name__", ""),
)
def test_a_right_function_passes(check, fn, capsys):
    result = check(fn)
    assert result.passed, str(result)
    assert capsys.readouterr().out.startswith("✅")


@pytest.mark.parametrize(
    ("check", "fn", "mistake"),
    [
        (grade.td_prediction, td_past_the_end, "past the end of the episode"),
        (grade.td_prediction, td_target, "returns the TD target"),
        (grade.td_prediction, td_no_gamma, "γ is missing"),
        (grade.td_prediction, td_from_s, "from s instead of s'"),
        (grade.n_step_return, g_past_the_end, "bootstrap after the episode has ended"),
        (grade.n_step_return, g_first_discounted, "first reward is discounted"),
        (grade.n_step_return, g_short_bootstrap, "one power too little"),
        (grade.n_step_return, g_undiscounted, "nothing is discounted"),
        (grade.policy_evaluation, evaluation_with_max, "value iteration, not policy evaluation"),
        (grade.policy_evaluation, evaluation_one_sweep, "stops after one sweep"),
    ],
    ids=lambda x: getattr(x, "__name__", None) or str(x)[:20],
)
def test_each_known_mistake_fails_and_is_named(check, fn, mistake):
    result = check(fn)
    assert not result.passed
    assert mistake in result.failures[0].mistake
    assert "expected" in str(result) and "yours" in str(result)


@pytest.mark.parametrize(
    ("check", "fn", "problem"),
    [
        (grade.td_prediction, td_writes_neighbour, "changed V of other states"),
        (grade.n_step_return, g_words, "return G, a number"),
        (grade.policy_evaluation, evaluation_values, "like V(s)"),
    ],
    ids=lambda x: getattr(x, "__name__", None) or str(x)[:20],
)
def test_an_unusable_answer_is_said_so(check, fn, problem):
    result = check(fn)
    assert not result.passed and problem in result.message


def test_an_untouched_stub_is_only_told_to_be_written(capsys):
    result = grade.td_prediction(td_stub)
    assert not result.passed and "not written yet" in result.message
    assert capsys.readouterr().out.strip().startswith("❌ td_prediction: not written yet")


def test_points_for_nbgrader():
    assert grade.n_step_return(g_right, points=2) == 2
    with pytest.raises(AssertionError, match="first reward is discounted"):
        grade.n_step_return(g_first_discounted, points=2)


def test_each_student_has_their_own_cases():
    mine, yours = lessons.variant("s1234"), lessons.variant("s42")
    assert mine.alpha != yours.alpha or mine.gamma != yours.gamma
    td_mine = [(c.alpha, c.gamma, c.r) for c in targets.td_cases(mine)]
    td_yours = [(c.alpha, c.gamma, c.r) for c in targets.td_cases(yours)]
    assert td_mine != td_yours
    assert [c.rewards for c in targets.return_cases(mine)] != [
        c.rewards for c in targets.return_cases(yours)
    ]
    assert grade.td_prediction(td_returning, variant=mine).passed


def test_predict_with_runs_the_students_rule_on_the_same_walks():
    """A right rule learns exactly the engine's estimates; a slip shows in the numbers."""
    right = grade.predict_with(td_returning, episodes=50, seed=3)
    assert right.problem is None
    np.testing.assert_allclose(right.yours, right.engine)
    assert "RMS error" in right.summary()

    def half_alpha(v, s, r, s_next, terminated, alpha, gamma):
        return td_returning(v, s, r, s_next, terminated, alpha / 2, gamma)

    slow = grade.predict_with(half_alpha, episodes=50, seed=3)
    assert not np.allclose(slow.yours, slow.engine)
    assert np.allclose(slow.engine, right.engine)


def test_predict_with_says_why_a_function_gave_no_answer():
    stopped = grade.predict_with(td_stub)
    assert stopped.yours is None
    assert "not written yet" in stopped.summary()
    assert "changed V of other states" in grade.predict_with(td_writes_neighbour).summary()
