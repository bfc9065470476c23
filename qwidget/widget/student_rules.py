"""The student's rule in the widget: ``update=`` and ``choose=`` drive the learning.

``qw.QLearningWidget(preset="Cliff", update=my_q_update, choose=my_epsilon_greedy)`` learns
with the student's own functions, with the signatures the graders of
``qwidget.lessons.grade`` use (``engine.student.UPDATE_SIGNATURES``): Q-learning's
``fn(q, s, a, r, s_next, terminated, alpha, gamma)``, Sarsa's with ``a_next`` after
``s_next``, Expected Sarsa's with ``epsilon`` last, and ε-greedy's
``fn(q_row, epsilon, rng) -> action``. ``w.update = fn`` swaps the rule in at any time and
``w.update = None`` brings the built-in one back (``choose`` likewise); Q is kept.

The engine's :class:`~qwidget.engine.student.StudentLearner` calls the functions (on copies,
under a time limit) and runs the built-in rule beside the student's; :class:`WatchedLearner`
adds the rule's new Q to each record, so the Q-update panel shows both and says where they
differ (in colour and in words), and the log counts those steps.

If the student's function raises, runs too long, calls the engine or returns something that
is no finite number, the step is undone as a whole (Q, counters, the agent: as before it),
a run or a training stops, and the Q-update panel shows the problem with its line of the
student's code (HTML-escaped). ``w.step()`` and ``w.train()`` then raise
``StudentCodeError`` in the cell as well.
"""

from __future__ import annotations

import inspect
import math
import weakref
from dataclasses import dataclass, fields, replace
from html import escape

import numpy as np

from ..engine.agents import METHODS, QLearner, Update
from ..engine.simulation import Simulation, StepRecord
from ..engine.student import UPDATE_SIGNATURES, StudentCodeError, StudentLearner, close
from ..engine.world import Action, GridWorld
from . import panels
from .running import LOCK
from .traits import refusing

__all__ = [
    "StudentHooks",
    "StudentUpdate",
    "WatchedLearner",
    "check_function",
    "choice_html",
    "log_html",
    "safe_step",
    "safe_train",
    "update_html",
    "with_rules",
]

#: The ε-greedy's parameters (``choose=``).
CHOOSE_SIGNATURE = ("q_row", "epsilon", "rng")
#: What the Q-update panel says about a learner the student's functions cannot drive as they
#: are (a method without a student version, an update of another signature).
_NOTES: weakref.WeakKeyDictionary[QLearner, str] = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class StudentUpdate(Update):
    """An update made by the student's function: ``new_q`` is theirs, ``rule_q`` the
    built-in rule's (the other numbers, target and TD error included, are the rule's)."""

    rule_q: float = math.nan

    @property
    def differs(self) -> bool:
        """Whether the student's new Q differs from the rule's (beyond rounding)."""
        return not close(self.new_q, self.rule_q)


class WatchedLearner(StudentLearner):
    """A :class:`StudentLearner` whose updates are :class:`StudentUpdate` records; Reset All
    also forgets how many updates differed.

    ``problem`` holds the last :class:`StudentCodeError` until the next update that works.
    """

    problem: StudentCodeError | None = None

    def _update(self, state, action, reward, next_state, terminated, next_action) -> Update:
        try:
            update = super()._update(state, action, reward, next_state, terminated, next_action)
        except StudentCodeError as error:
            self.problem = error
            raise
        self.problem = None
        if self.student_update is None:
            return update
        # The rule's own arithmetic (QLearner._update): old Q + α · TD error, the rule's.
        rule_q = update.old_q + update.alpha * update.td_error
        values = {field.name: getattr(update, field.name) for field in fields(Update)}
        return StudentUpdate(**values, rule_q=rule_q)

    def _choose(self, state):
        try:
            choice = super()._choose(state)
        except StudentCodeError as error:
            self.problem = error
            raise
        return choice

    def reset(self) -> None:
        super().reset()
        self.differences = self.updates = 0
        self.largest_difference = 0.0
        self.problem = None


def check_function(role: str, fn: object, method: str) -> object:
    """``fn`` if it is None or a function the ``method``'s student signature can call.

    Raises
    ------
    ValueError
        If ``fn`` is not callable, takes another number of arguments, or ``method`` has no
        student version (only Q-learning, Sarsa and Expected Sarsa have).
    """
    if fn is None:
        return None
    if not callable(fn):
        raise ValueError(f"{role} must be a function or None, got {fn!r}")
    if method not in UPDATE_SIGNATURES:
        allowed = ", ".join(METHODS[name] for name in UPDATE_SIGNATURES)
        raise ValueError(
            f"{role}= needs one of {allowed}; the method is {METHODS[method]}: set w.method first"
        )
    names = UPDATE_SIGNATURES[method] if role == "update" else CHOOSE_SIGNATURE
    try:
        inspect.signature(fn).bind(*names)
    except TypeError:
        what = f"{METHODS[method]}'s update" if role == "update" else "an ε-greedy"
        raise ValueError(
            f"{role} must take {len(names)} arguments, as {what} does: "
            f"{getattr(fn, '__name__', 'fn')}({', '.join(names)})"
        ) from None
    except ValueError:  # a builtin without a signature: let the call tell
        pass
    return fn


def with_rules(learner: QLearner, update, choose) -> QLearner:
    """``learner``, or a learner with its parameters and state that uses the student's
    functions (a plain ``QLearner`` again when both are None)."""
    student = update is not None or choose is not None
    if not student and not isinstance(learner, WatchedLearner):
        return learner  # a plain learner, or a StudentLearner made outside the widget
    if student and learner.method not in UPDATE_SIGNATURES:
        return with_rules(learner, None, None)
    config = learner.config()
    new = WatchedLearner(update=update, choose=choose, **config) if student else QLearner(**config)
    new.set_state(learner.get_state())
    if isinstance(learner, StudentLearner) and isinstance(new, StudentLearner):
        new.differences, new.updates = learner.differences, learner.updates
        new.largest_difference = learner.largest_difference
    return new


def safe_step(sim: Simulation) -> StepRecord:
    """``sim.step()``; if the student's function fails, ``sim`` goes back to just before the
    step (the step's partial changes undone) and the ``StudentCodeError`` is raised."""
    if not isinstance(sim.learner, StudentLearner):
        return sim.step()
    before = sim.snapshot()
    try:
        return sim.step()
    except StudentCodeError:
        sim.restore(before)
        raise


def safe_train(sim: Simulation, episodes: int, progress=None) -> np.ndarray:
    """``sim.train(episodes)``, each step through :func:`safe_step` with a student's rule."""
    if not isinstance(sim.learner, StudentLearner):
        return sim.train(episodes, progress=progress)
    returns = np.empty(episodes)
    for done in range(episodes):
        episode = sim.episode
        while sim.episode == episode:
            safe_step(sim)
        returns[done] = sim.episode_rewards[-1]
        if progress is not None:
            progress(done + 1, episodes)
    return returns


# -- the panels ------------------------------------------------------------------------------


def _problem_html(error: StudentCodeError) -> str:
    problem = error.problem
    return (
        f'<div class="qw-student qw-student-error"><b>Your {escape(error.role)} '
        f"{escape(problem.heading)}</b>: {problem.html()}<br>The step was undone: Q is as it "
        "was before it, and the run paused. Fix the function, assign it again "
        "(<code>w.update = …</code>) and press Step or Run.</div>"
    )


def involved(sim: Simulation) -> bool:
    """Whether the Q-update panel has the student's rule to show: a problem with their
    function, a note on it, or a step it computed."""
    learner = sim.learner
    if getattr(learner, "problem", None) is not None or _NOTES.get(learner) is not None:
        return True
    return isinstance(getattr(sim.last, "update", None), StudentUpdate)


def update_html(sim: Simulation, world: GridWorld | None = None) -> str:
    """The Q-update panel: the built-in rule's arithmetic, and beside it the student's new
    Q, marked when it differs; or the problem of the student's function."""
    learner, record = sim.learner, sim.last
    problem = getattr(learner, "problem", None)
    if problem is not None:  # no step to show: it was undone
        return f'<div class="qw-h">Q-update calculation</div>{_problem_html(problem)}'
    note = _NOTES.get(learner)
    if note is not None:
        return panels.update_html(record, world) + (
            f'<div class="qw-student qw-student-differs">{escape(note)}</div>'
        )

    update = getattr(record, "update", None)
    if not isinstance(update, StudentUpdate):
        return panels.update_html(record, world)
    values = {field.name: getattr(update, field.name) for field in fields(Update)}
    rule = Update(**{**values, "new_q": update.rule_q})
    shown = panels.update_html(replace(record, update=rule), world)
    if update.differs:
        gap = update.new_q - update.rule_q
        side = "higher" if gap > 0 else "lower"
        verdict = (
            f'<span class="qw-student-differs">✗ differs: yours is '
            f"{panels.number(abs(gap))} {side}</span> (Q takes your value)"
        )
    else:
        verdict = '<span class="qw-student-agrees">✓ the same as the rule</span>'
    return shown + (
        f'<div class="qw-student">Your update: new Q(s,a) = <b class="qw-num">'
        f'{panels.number(update.new_q)}</b> · the rule\'s: <span class="qw-num">'
        f"{panels.number(update.rule_q)}</span> → {verdict}</div>"
    )


def choice_html(sim: Simulation, world: GridWorld | None = None) -> str:
    """The action panel; a choice of the student's ε-greedy, which makes no roll the widget
    sees, says which action it chose and whether that is a best one."""
    record, learner = sim.last, sim.learner
    choice = getattr(record, "choice", None)
    chosen_by_student = (
        isinstance(learner, StudentLearner)
        and learner.student_choose is not None
        and choice is not None
        and math.isnan(choice.roll)
        and not getattr(choice, "manual", False)
    )
    if not chosen_by_student:
        return panels.choice_html(record, world)
    x, y = record.position
    name = f"{Action(choice.action).name} {panels.ARROWS[Action(choice.action)]}"
    best = ", ".join(Action(a).name for a in choice.greedy)
    verdict = "not a best action" if choice.explored else "a best action"
    lines = [
        f'In s = ({x},{y}) your ε-greedy (ε = <span class="qw-num">{choice.epsilon:.3f}</span>)'
        f" chose <b>{name}</b>: {verdict} (best: {best}).",
        panels._q_row(choice.q_values, choice.greedy, choice.action),
    ]
    slipped = panels.slip_text(record, world)
    if slipped:
        lines.append(f'<span class="qw-slip">Ice: {escape(slipped)}</span>')
    body = "".join(f"<div>{line}</div>" for line in lines)
    return f'<div class="qw-h">Action determination</div>{body}'


def log_html(sim: Simulation, world: GridWorld | None = None) -> str:
    """The log, headed by how many of the student's updates differed from the rule."""
    shown = panels.log_html(sim.log, world=world)
    learner = sim.learner
    if not isinstance(learner, StudentLearner) or learner.student_update is None:
        return shown
    differed = learner.differences
    css = "qw-student-differs" if differed else "qw-student-agrees"
    largest = f", by up to {learner.largest_difference:.3g}" if differed else ""
    line = (
        f'<div class="qw-student {css}">Your update differed from the rule in {differed} '
        f"of {learner.updates} steps{largest}.</div>"
    )
    return shown.replace('<div class="qw-log">', line + '<div class="qw-log">', 1)


# -- the widget's side ---------------------------------------------------------------------


class StudentHooks:
    """``update`` and ``choose`` of ``QLearningWidget`` (it has them); they use the widget's
    ``_simulation``, ``method``, ``panels``, ``errors`` and ``render()``."""

    _student_update = _student_choose = None

    @property
    def update(self):
        """The student's update rule that the widget learns with, or None for the built-in
        one. Assign a function with the method's signature (see ``student_rules``)."""
        return self._student_update

    @update.setter
    def update(self, fn) -> None:
        self._set_rules(fn, self._student_choose)

    @property
    def choose(self):
        """The student's ε-greedy ``fn(q_row, epsilon, rng) -> action`` that picks the
        widget's actions, or None for the built-in choice."""
        return self._student_choose

    @choose.setter
    def choose(self, fn) -> None:
        self._set_rules(self._student_update, fn)

    def _set_rules(self, update, choose) -> None:
        with refusing(), LOCK:
            update = check_function("update", update, self.method)
            choose = check_function("choose", choose, self.method)
            self._student_update, self._student_choose = update, choose
            self._use_rules(self._simulation)
        if getattr(self, "_ready", False):
            self.render()

    def _use_rules(self, sim: Simulation) -> None:
        """Make ``sim`` learn with the student's functions (a new simulation, a new method)."""
        update, choose = self._student_update, self._student_choose
        learner = sim.learner = with_rules(sim.learner, update, choose)
        if (update or choose) and not isinstance(learner, StudentLearner):
            allowed = ", ".join(METHODS[name] for name in UPDATE_SIGNATURES)
            _NOTES[learner] = (
                f"{METHODS[learner.method]} has no student version: the built-in rule learns. "
                f"Your functions work with {allowed}."
            )
        elif update is not None:
            try:
                check_function("update", update, learner.method)
            except ValueError as error:
                _NOTES[learner] = (
                    f"Careful: {error}. Assign w.update = your {learner.method} update."
                )

    def _learn_step(self) -> StepRecord:
        return self._guarded_rules(lambda: safe_step(self._simulation))

    def _learn_train(self, episodes: int, progress=None) -> np.ndarray:
        return self._guarded_rules(lambda: safe_train(self._simulation, episodes, progress))

    def _guarded_rules(self, action):
        try:
            return action()
        except StudentCodeError as error:
            self.panels.say(f"Paused: your {error.role} failed (see the Q-update panel).", True)
            self.render()
            raise

    def _reported(self, error: BaseException) -> None:
        """What the run loop reports: a student's error is shown in the panels already."""
        if not isinstance(error, StudentCodeError):
            self.errors.report(error)
