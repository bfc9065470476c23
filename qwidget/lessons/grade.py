"""Graders for the functions students write: the update rules, ε-greedy, value iteration.

Each grader tries the student's function on many cases, prints a one-line verdict and returns
a :class:`~qwidget.lessons.grading.report.Grade`, which a notebook shows as a report: the one
case that shows what is wrong, in the seed's notation, and the name of the mistake when a
known mistake explains every case.

With ``points=k`` a grader is an nbgrader test cell: it raises ``AssertionError`` with the
report when the function fails and returns ``k`` when it passes. With ``variant=`` the cases
(and the design questions' worlds) are a student's own (see ``lessons.variant``).

The student's code runs under a time limit and a watch on the package's own engine (see
``qwidget.engine.sandbox``): a function that raises, loops, returns the wrong type or only
wraps ``QLearner.update`` or ``qw.value_iteration`` is reported as such, and the notebook
carries on.

=============================  ==============================================================
``q_update(fn)``               ``fn(q, s, a, r, s_next, terminated, alpha, gamma)``
``sarsa_update(fn)``           ``fn(q, s, a, r, s_next, a_next, terminated, alpha, gamma)``
``expected_sarsa_update(fn)``  ``fn(q, s, a, r, s_next, terminated, alpha, gamma, epsilon)``
``epsilon_greedy(fn)``         ``fn(q_row, epsilon, rng) -> action``
``value_iteration(fn)``        ``fn(world, gamma) -> ndarray (n_states, 4)``
``greedy_policy(fn)``          ``fn(q_row) -> set of best actions``
``td_prediction(fn)``          ``fn(v, s, r, s_next, terminated, alpha, gamma)`` -> new V(s)
``n_step_return(fn)``          ``fn(rewards, bootstrap, gamma, terminated)`` -> G
``policy_evaluation(fn)``      ``fn(world, policy, gamma) -> Q^π`` (policy: an action per state)
``design(name, answer)``       ``answer = {"step": ..., "gamma": ..., "slip": ...}`` (the cliff's
                               questions and CS188's discount grid's, ``DISCOUNT_QUESTIONS``)
=============================  ==============================================================

An update may change ``q[s, a]`` in place, return the new Q(s, a), or both (or return the
whole new table); it always gets a copy. When ``terminated`` is True, Sarsa's ``a_next`` is
still an action, which the rule must not use.
"""

from __future__ import annotations

from .grading.choices import grade_epsilon_greedy, grade_greedy_policy
from .grading.design import QUESTIONS, grade_design
from .grading.discount import DISCOUNT_QUESTIONS, grade_discount
from .grading.planning import grade_value_iteration
from .grading.report import Failure, Grade, finish
from .grading.targets import grade_n_step_return, grade_policy_evaluation, grade_td_prediction
from .grading.training import Estimates, Plan, Training, plan_with, predict_with, train_with
from .grading.updates import grade_update
from .variants import Variant
from .variants import variant as _variant

__all__ = [
    "DISCOUNT_QUESTIONS",
    "Estimates",
    "QUESTIONS",
    "Failure",
    "Grade",
    "Plan",
    "Training",
    "design",
    "epsilon_greedy",
    "expected_sarsa_update",
    "greedy_policy",
    "n_step_return",
    "policy_evaluation",
    "predict_with",
    "plan_with",
    "q_update",
    "sarsa_update",
    "td_prediction",
    "train_with",
    "value_iteration",
]


def _checked(fn, variant: Variant | None) -> Variant:
    if not callable(fn):
        raise TypeError(f"pass your function itself (its name, without brackets), got {fn!r}")
    if variant is not None and not isinstance(variant, Variant):
        raise TypeError(f"variant must come from lessons.variant(...), got {variant!r}")
    return _variant() if variant is None else variant


def q_update(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade a Q-learning update ``fn(q, s, a, r, s_next, terminated, alpha, gamma)``.

    Parameters
    ----------
    fn : callable
        The student's function.
    points : float, optional
        For nbgrader: raise ``AssertionError`` with the report on failure, return ``points``
        on success.
    variant : Variant, optional
        Whose cases to draw (``lessons.variant(student_id)``); the lesson's own by default.

    Returns
    -------
    Grade or float
        The grade, or ``points`` when given and passed.

    Raises
    ------
    AssertionError
        When ``points`` is given and the function fails.
    TypeError
        If ``fn`` is not callable or ``variant`` is not a ``Variant``.
    """
    return finish(grade_update(fn, "q-learning", "q_update", _checked(fn, variant)), points)


def sarsa_update(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade a Sarsa update ``fn(q, s, a, r, s_next, a_next, terminated, alpha, gamma)``.

    Parameters, returns and raises as for :func:`q_update`.
    """
    return finish(grade_update(fn, "sarsa", "sarsa_update", _checked(fn, variant)), points)


def expected_sarsa_update(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade an Expected Sarsa update
    ``fn(q, s, a, r, s_next, terminated, alpha, gamma, epsilon)``.

    The look-ahead is the value of s' under the ε-greedy policy: every action weighted by
    ε / 4, the best ones sharing 1 - ε on top. Parameters, returns and raises as for
    :func:`q_update`.
    """
    grade = grade_update(fn, "expected-sarsa", "expected_sarsa_update", _checked(fn, variant))
    return finish(grade, points)


def epsilon_greedy(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade an ε-greedy choice ``fn(q_row, epsilon, rng) -> action`` by statistics.

    With probability ε the action is drawn uniformly from all four, best ones included;
    otherwise it is a best action, ties broken at random; every random number comes from
    ``rng``. How the tolerances are set (a correct function fails with probability at most
    10⁻⁶, each known mistake passes with at most 10⁻⁶) is in
    :mod:`qwidget.lessons.grading.choices`. Parameters, returns and raises as for
    :func:`q_update`.
    """
    grade = grade_epsilon_greedy(fn, "epsilon_greedy", _checked(fn, variant))
    return finish(grade, points)


def value_iteration(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade value iteration ``fn(world, gamma) -> Q`` (shape ``(n_states, 4)``).

    The function may read the model only through ``world.outcomes(s, a)`` (and the world's
    other public attributes); its Q must match the engine's Q* within 10⁻³ on every state the
    agent can stand on. Parameters, returns and raises as for :func:`q_update`.
    """
    grade = grade_value_iteration(fn, "value_iteration", _checked(fn, variant))
    return finish(grade, points)


def greedy_policy(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade ``fn(q_row) -> set of best actions`` (all of them when several tie).

    Any set, list, tuple or 1-D array of action numbers is accepted. Parameters, returns and
    raises as for :func:`q_update`.
    """
    grade = grade_greedy_policy(fn, "greedy_policy", _checked(fn, variant))
    return finish(grade, points)


def td_prediction(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade TD(0)'s update of a state value ``fn(v, s, r, s_next, terminated, alpha, gamma)``.

    ``v`` is a copy of the value table (one number per state); the function returns the new
    V(s), writes it into ``v[s]``, or both: V(s) + α [R + γ V(s') - V(s)], with the target R
    alone when ``terminated``. Parameters, returns and raises as for :func:`q_update`.
    """
    grade = grade_td_prediction(fn, "td_prediction", _checked(fn, variant))
    return finish(grade, points)


def n_step_return(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade the n-step return ``fn(rewards, bootstrap, gamma, terminated) -> G``.

    ``rewards`` lists R_{t+1} ... R_{t+n}; ``bootstrap`` is the estimate of the state reached
    after them, which counts (weighted by γ^n) only when the episode has not ``terminated``.
    Parameters, returns and raises as for :func:`q_update`.
    """
    grade = grade_n_step_return(fn, "n_step_return", _checked(fn, variant))
    return finish(grade, points)


def policy_evaluation(fn, points: float | None = None, *, variant: Variant | None = None):
    """Grade policy evaluation ``fn(world, policy, gamma) -> Q^π`` (shape ``(n_states, 4)``).

    ``policy`` is an array with one action per state; the function reads the model through
    ``world.outcomes(s, a)`` and must match ``qw.evaluate_policy`` within 10⁻³ on every state
    the agent can stand on. Parameters, returns and raises as for :func:`q_update`.
    """
    grade = grade_policy_evaluation(fn, "policy_evaluation", _checked(fn, variant))
    return finish(grade, points)


def design(name: str, answer, points: float | None = None, *, variant: Variant | None = None):
    """Grade a design question: do the chosen rules give the asked-for best route?

    Parameters
    ----------
    name : str
        The question: ``"cliff-hug"`` or ``"cliff-long-way"`` (``QUESTIONS``, on the student's
        own cliff), or one of CS188's discount-grid questions (``DISCOUNT_QUESTIONS``:
        ``"discount-close-risky"``, ``"discount-close-safe"``, ``"discount-distant-risky"``,
        ``"discount-distant-safe"``, ``"discount-no-exit"``), on ``DiscountGrid``.
    answer : dict
        ``{"step": float, "gamma": float, "slip": float}``: the step reward in [-10, 10],
        γ in [0, 1] and the slip in [0, 0.9].
    points, variant
        As for :func:`q_update`.

    Raises
    ------
    ValueError
        If there is no question called ``name``.
    AssertionError
        When ``points`` is given and the answer is wrong.
    """
    if variant is not None and not isinstance(variant, Variant):
        raise TypeError(f"variant must come from lessons.variant(...), got {variant!r}")
    if name in DISCOUNT_QUESTIONS:
        return finish(grade_discount(name, answer), points)
    if name not in QUESTIONS:
        every = ", ".join([*QUESTIONS, *DISCOUNT_QUESTIONS])
        raise ValueError(f"unknown design question {name!r}; choose one of: {every}")
    grade = grade_design(name, answer, _variant() if variant is None else variant)
    return finish(grade, points)
