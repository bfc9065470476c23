"""Exercises whose answers stay out of the notebooks.

A lesson asks for a number or a word and calls ``check("exercise-name", answer)``. The expected
answer lives here, computed by the engine where it can be, so neither the notebook's text nor
its stored outputs show it. Help comes in two levels, counted per exercise for as long as the
kernel runs: after the first wrong answer a nudge (``hint``), after the second the worked
reasoning (``worked``), which sets the calculation up and leaves its last step to the student.
Once an answer has been checked right, ``confirm(name)`` lets the next cell show the engine's
own working; before that the cell only says to check an answer first.

Teachers add their own exercises with :func:`exercise`. The package's own are registered
below, one ``_add(...)`` call each, in the section of their lesson.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import engine as _engine  # the answers are computed by the engine itself

__all__ = ["EXERCISES", "Exercise", "ask", "check", "confirm", "exercise", "is_right"]

UNANSWERED = "✏️  Replace ... with your answer, then run the cell again."
LOCKED = "🔒 Check your answer above first; this cell then shows the engine's own working."


@dataclass(frozen=True)
class Exercise:
    """One question and the help that goes with it.

    Attributes
    ----------
    name : str
        The key the notebook passes to ``check``.
    expected : callable
        Returns the right answer: a number, a string, or a tuple of accepted strings.
    hint : str
        The nudge shown after the first wrong answer: where to look, not what to find.
    worked : str
        The worked reasoning shown after the second and every later wrong answer.
    explanation : str
        Said after a right answer.
    tolerance : float
        For numbers: how far off an answer may be.
    builtin : bool
        True for the package's own exercises, which cannot be replaced.
    question : str
        For an exercise with each student's numbers (a lesson's closing check, see
        :mod:`~qwidget.lessons.quizzes`): the question, printed by ``ask``. Empty otherwise.
    numbers : callable or None
        For such an exercise: the function of a :class:`~qwidget.lessons.Variant` that gives
        the numbers the texts quote, ``"answer"`` among them; ``expected`` is then unused, and
        ``question``, ``hint``, ``worked`` and ``explanation`` are templates filled with those
        numbers and the variant's (``{alpha}``, ``{gamma}``, ``{step}``, ...).
    """

    name: str
    expected: Callable[[], object] = field(repr=False)
    hint: str = field(repr=False)
    worked: str = field(repr=False)
    explanation: str = field(default="", repr=False)
    tolerance: float = 1e-6
    builtin: bool = False
    question: str = field(default="", repr=False)
    numbers: Callable[..., dict] | None = field(default=None, repr=False)

    @property
    def varies(self) -> bool:
        """Whether each student has their own numbers (``check(..., variant=me)``)."""
        return self.numbers is not None


_REGISTRY: dict[str, Exercise] = {}

#: Every exercise by name, read-only: register with :func:`exercise`.
EXERCISES = types.MappingProxyType(_REGISTRY)

# Progress in this kernel session: wrong answers per exercise, and the exercises answered right.
_WRONG: dict[str, int] = {}
_SOLVED: set[str] = set()


def _text(label: str, value, *, required: bool = True) -> str:
    if not isinstance(value, str) or (required and not value.strip()):
        kind = "a non-empty string" if required else "a string"
        raise ValueError(f"{label} must be {kind}, got {value!r}")
    return value


def _checked_answer(name: str, value):
    """``value`` if it can be an expected answer, else a ``ValueError`` saying what can."""
    words = value if isinstance(value, tuple) else (value,)
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        if math.isfinite(value):
            return value
    elif value != () and all(isinstance(word, str) and word.strip() for word in words):
        return value
    raise ValueError(
        f"the expected answer of exercise {name!r} must be a finite number, a non-empty string "
        f"or a tuple of non-empty strings, got {value!r}"
    )


def _build(name, expected, hint, worked, explanation, tolerance, builtin) -> Exercise:
    name = _text("name", name).strip()
    if callable(expected):
        value = expected
    else:
        answer = _checked_answer(name, expected)
        value = lambda: answer  # noqa: E731 - a value stands in for a computation
    if isinstance(tolerance, bool) or not isinstance(tolerance, numbers.Real):
        raise ValueError(f"tolerance must be a number, got {tolerance!r}")
    if not (math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be finite and at least 0, got {tolerance!r}")
    return Exercise(
        name,
        value,
        _text("hint", hint),
        _text("worked", worked),
        _text("explanation", explanation, required=False),
        float(tolerance),
        builtin,
    )


def _forget(name: str | None = None) -> None:
    """Forget the progress on exercise ``name`` (or on all): as if the kernel had restarted."""
    if name is None:
        _WRONG.clear()
        _SOLVED.clear()
    else:
        _WRONG.pop(name, None)
        _SOLVED.discard(name)


def exercise(
    name: str,
    expected,
    *,
    hint: str,
    worked: str,
    tolerance: float = 1e-6,
    explanation: str = "",
) -> Exercise:
    """Register an exercise, so that ``check(name, answer)`` and ``confirm(name)`` work for it.

    Registering a name again replaces the earlier exercise of that name and forgets the
    progress on it, so a teacher's cell can be re-run. The package's own exercises cannot be
    replaced: their names are taken.

    Parameters
    ----------
    name : str
        The key the notebook passes to ``check``.
    expected : number, str, tuple of str, or callable
        The right answer, or a function of no arguments that computes it with the engine when
        an answer is checked (so the notebook never holds the number). Words are compared
        without regard to case or surrounding spaces; a tuple lists every accepted spelling.
    hint : str
        The nudge after the first wrong answer: where to look, not what to find.
    worked : str
        The worked reasoning after the second and later wrong answers.
    tolerance : float
        For numbers: how far off an answer may be and still count as right.
    explanation : str
        Said after a right answer.

    Returns
    -------
    Exercise
        The registered record (its repr shows no answer).

    Raises
    ------
    ValueError
        If ``name`` is one of the package's exercises, or a field is of the wrong kind (an
        ``expected`` value is checked here, a callable's result when an answer is checked).

    Examples
    --------
    >>> import qwidget as qw
    >>> from qwidget import lessons
    >>> _ = lessons.exercise(
    ...     "walls-start-value",
    ...     lambda: qw.value_iteration(qw.presets.load("Walls"), gamma=0.9)[0].max(),
    ...     hint="Follow the way round the wall and discount each step.",
    ...     worked="V*(start) = -1 + 0.9 × V*(next cell), all along the route to the goal.",
    ...     tolerance=0.01,
    ... )
    >>> lessons.check("walls-start-value", 24.52)
    ✅ Right!
    """
    record = _build(name, expected, hint, worked, explanation, tolerance, builtin=False)
    if record.name in _REGISTRY and _REGISTRY[record.name].builtin:
        raise ValueError(
            f"{record.name!r} is one of qwidget's own exercises and cannot be replaced; "
            "choose another name"
        )
    _REGISTRY[record.name] = record
    _forget(record.name)
    return record


def _add(name: str, expected, hint: str, worked: str, explanation: str, tolerance=1e-6) -> None:
    """Register one of the package's own exercises (a name may be used once)."""
    if name in _REGISTRY:
        raise ValueError(f"exercise {name!r} is defined twice")
    _REGISTRY[name] = _build(name, expected, hint, worked, explanation, tolerance, builtin=True)


def _add_varying(
    name: str, numbers, question: str, hint: str, worked: str, explanation: str, tolerance
) -> Exercise:
    """Register one of the package's exercises with each student's numbers (see ``quizzes``)."""
    if name in _REGISTRY:
        raise ValueError(f"exercise {name!r} is defined twice")
    if not callable(numbers):
        raise ValueError(f"numbers must be a function of a variant, got {numbers!r}")
    record = _build(name, 0, hint, worked, explanation, tolerance, builtin=True)
    record = dataclasses.replace(record, question=_text("question", question), numbers=numbers)
    _REGISTRY[name] = record
    return record


def _exercise(name: str) -> Exercise:
    if not isinstance(name, str) or name not in _REGISTRY:
        raise ValueError(f"unknown exercise {name!r}; the exercises are: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def _fields(exercise_: Exercise, variant) -> dict:
    """The numbers an exercise with per-student numbers quotes, for ``variant`` (None: the
    lesson's own)."""
    from .variants import variant as lesson_variant  # variants imports the engine only

    if variant is None:
        variant = lesson_variant()
    elif not hasattr(variant, "rewards") or not hasattr(variant, "alpha"):
        raise ValueError(
            f"variant must be what lessons.variant(...) returns, got {variant!r}; "
            'e.g. me = lessons.variant("your id")'
        )
    rewards = variant.rewards
    fields = dict(
        who=variant.label,
        alpha=variant.alpha,
        gamma=variant.gamma,
        epsilon=variant.epsilon,
        step=rewards.step,
        wall=rewards.wall,
        pit=rewards.pit,
        goal=rewards.goal,
        preset=variant.preset,
        cliff_width=variant.cliff_width,
    )
    fields.update(exercise_.numbers(variant))
    return fields


def _solution(name: str, variant=None):
    """The expected answer of exercise ``name`` (for ``variant``, if its numbers vary): for the
    tests and the teacher's answer sheet, not for the lessons."""
    exercise_ = _exercise(name)
    if exercise_.varies:
        return _checked_answer(name, _fields(exercise_, variant)["answer"])
    if variant is not None:
        raise ValueError(
            f"exercise {name!r} has the same numbers for every student: call it without variant="
        )
    return _checked_answer(name, exercise_.expected())


def _say(exercise_: Exercise, text: str, variant) -> str:
    """``text`` with the exercise's numbers filled in, if they vary by student."""
    return text.format(**_fields(exercise_, variant)) if exercise_.varies else text


def ask(name: str, variant=None) -> None:
    """Print the question of a lesson's closing check, with the student's own numbers.

    Parameters
    ----------
    name : str
        The check, e.g. ``"check-update-rule"``.
    variant : Variant, optional
        ``lessons.variant("your id")``; without it, the lesson's own numbers.

    Raises
    ------
    ValueError
        If ``name`` is no exercise with per-student numbers.
    """
    exercise_ = _exercise(name)
    if not exercise_.varies:
        raise ValueError(
            f"exercise {name!r} has no question to ask: its question is in the lesson's text"
        )
    fields = _fields(exercise_, variant)
    print(f"With {fields['who']}:")
    print(exercise_.question.format(**fields))


def _matches(answer, expected, tolerance: float) -> bool:
    if isinstance(expected, numbers.Real) and not isinstance(expected, bool):
        if isinstance(answer, bool):  # float(True) is 1.0, but True is no number of moves
            return False
        try:
            number = float(answer)
        except (TypeError, ValueError):
            return False
        return math.isfinite(number) and abs(number - float(expected)) <= tolerance
    accepted = expected if isinstance(expected, tuple) else (expected,)
    words = str(answer).strip().lower()
    return any(words == option.strip().lower() for option in accepted)


def check(name: str, answer, *, variant=None) -> None:
    """Say whether ``answer`` is right for exercise ``name``, without revealing it if not.

    Prints one verdict: the explanation after a right answer; after a wrong one the nudge the
    first time and the worked reasoning from the second time on (wrong answers are counted per
    exercise for as long as the kernel runs). With the placeholder ``...`` it only asks for an
    answer. It returns nothing, so a cell shows the verdict alone.

    A lesson's closing check has each student's own numbers: pass the student's
    ``variant=lessons.variant("id")`` (the same one ``ask`` printed the question for); the
    hint and the worked reasoning then quote those numbers.

    Raises
    ------
    ValueError
        If there is no exercise called ``name``, its expected answer is not of a kind
        that can be checked, or a ``variant`` is given to an exercise whose numbers are the
        same for everyone.
    """
    exercise_ = _exercise(name)
    expected = _solution(name, variant)
    if answer is ...:
        print(UNANSWERED)
        return
    if _matches(answer, expected, exercise_.tolerance):
        _SOLVED.add(exercise_.name)
        print(f"✅ Right! {_say(exercise_, exercise_.explanation, variant)}".rstrip())
        return
    _WRONG[exercise_.name] = _WRONG.get(exercise_.name, 0) + 1
    if _WRONG[exercise_.name] == 1:
        print(f"❌ Not yet ({answer!r}). Hint: {_say(exercise_, exercise_.hint, variant)}")
    else:
        worked = _say(exercise_, exercise_.worked, variant)
        print(f"❌ Not yet ({answer!r}). Worked reasoning: {worked}")


def is_right(name: str, answer, *, variant=None) -> bool:
    """Whether ``answer`` is right for exercise ``name``: ``check`` without printing or counting."""
    exercise_ = _exercise(name)
    expected = _solution(name, variant)
    return answer is not ... and _matches(answer, expected, exercise_.tolerance)


def confirm(name: str) -> bool:
    """Whether exercise ``name`` has been answered right in this session, said so if not.

    For the cell after an exercise that shows the engine's own working::

        if lessons.confirm("update-second-step"):
            print(learner.update(s, a, reward, s_next, terminated).describe())

    Until the student's ``check`` has succeeded it prints that the answer must be checked
    first and returns False, so the working (and the number) never shows before the student
    has found it, and never in a notebook's stored outputs.

    Raises
    ------
    ValueError
        If there is no exercise called ``name``.
    """
    exercise_ = _exercise(name)
    if exercise_.name in _SOLVED:
        return True
    print(LOCKED)
    return False


# -- Lessons 0-4 ---------------------------------------------------------------------------


def _simple_optimal_return() -> float:
    """With γ = 1 the start's optimal value on Simple is the best episode's total reward."""
    return float(_engine.value_iteration(_engine.presets.load("Simple"), gamma=1.0).max(axis=1)[0])


_add(
    "welcome-shortest-path",
    # Every move but the last costs 1 and the last earns 100, so moves = 101 - best return.
    lambda: round(101 - _simple_optimal_return()),
    "Each move goes one cell up, down, left or right. How many columns and how many rows lie "
    "between 🚀 and 🏆?",
    "The trophy is 4 columns to the right of the rocket and 4 rows below it. A move covers one "
    "cell in one direction, so a route needs 4 moves right and 4 moves down, in any order, and "
    "none can be shorter. Add the two.",
    "4 moves right and 4 moves down, in any order: 8 moves, and no route is shorter.",
)
_add(
    "rewards-shortest-episode",
    _simple_optimal_return,
    "Add up the reward of every move of a shortest route. Is one of those moves different "
    "from the others?",
    "A shortest route has 8 moves (4 right and 4 down). The first 7 land on empty cells and "
    "cost -1 each; the 8th lands on the goal and earns +100. The total is 7 × (-1) + 100.",
    "7 moves at -1 each, then +100 for the goal: -7 + 100 = 93.",
)
_add(
    "rewards-bump-episode",
    lambda: _engine.presets.load("Simple").step(0, _engine.Action.UP)[1] + _simple_optimal_return(),
    "Where is the agent after the bump, and how much of the route is still ahead of it?",
    "A bump costs -5 and leaves the agent on the start, so the whole shortest route is still "
    "ahead of it. Add the bump's -5 to the total of the shortest episode (the previous "
    "exercise).",
    "The bump costs -5 and moves nothing; then the 93 of the shortest route: 88.",
)
_add(
    "q-table-size",
    lambda: _engine.QLearner(_engine.presets.load("CliffWalking").n_states).q.size,
    "The table has one row per state and one column per action.",
    "A grid of 4 rows and 12 columns has 4 × 12 cells, and each cell is a state with a row of "
    "its own. Each row holds one value per action, and there are 4 actions. Multiply the "
    "number of states by 4.",
    "4 × 12 = 48 states, times 4 actions: 192 Q-values.",
)

#: The four values lesson 2 writes into the cell (3, 1), in action order (up, down, left, right).
LOOKAHEAD_VALUES = (4.4, 8.6, 6.1, 1.5)

_add(
    "q-lookahead-value",
    lambda: max(LOOKAHEAD_VALUES),
    "max Q(s', a') reads the cell the move lands on, not the cell it leaves. Where does RIGHT "
    "from (2, 1) land?",
    "RIGHT from (2, 1) lands on s' = (3, 1). Its four values are the ones printed just above "
    "the exercise; max Q(s', a') is the largest of those four.",
    "s' = (3, 1), and the largest of its four values is DOWN's 8.6. The agent only reads it; "
    "it has not moved down.",
)
_add(
    "q-lookahead-action",
    ("down", "1", "↓", "action.down"),
    "Which of the four arrows of s' = (3, 1) holds the value you found?",
    "The values of (3, 1) are printed in the order up, down, left, right. Find the largest and "
    "type the name of the action it belongs to.",
    "DOWN holds 8.6. The agent does not take it yet: when the next step begins it chooses "
    "afresh, and if it explores that may be another action.",
)
_add(
    "update-second-step",
    lambda: _second_identical_update(),
    "The old value is no longer 0. What did the first update leave in Q((0,0), right)?",
    "Old Q = -0.1. Every arrow of (1, 0) is still 0, so the target is -1 + 0.9 × 0 = -1. The "
    "TD error is target - old Q = -1 - (-0.1) = -0.9. The new value is old Q + 0.1 × TD error "
    "= -0.1 + 0.1 × (-0.9): work out that last line.",
    "-0.1 + 0.1 × (-1 - (-0.1)) = -0.1 - 0.09 = -0.19. Not -0.2: each update closes a tenth of "
    "the gap that remains to the target.",
    tolerance=0.005,
)
_add(
    "update-with-lookahead",
    lambda: _lookahead_update(),
    "The look-ahead is no longer 0: what is the best arrow of (1, 0) worth now?",
    "Old Q = -0.1. max Q((1, 0), a') = 10, so the target is -1 + 0.9 × 10 = 8. The TD error is "
    "8 - (-0.1) = 8.1. The new value is -0.1 + 0.1 × 8.1: work it out.",
    "-0.1 + 0.1 × (8 - (-0.1)) = -0.1 + 0.81 = 0.71: a positive surprise raises Q, although "
    "the move itself cost -1.",
    tolerance=0.005,
)
_add(
    "bellman-bump",
    lambda: _q_star("Walls", 4, 1, "RIGHT"),
    "RIGHT from (4, 1) runs into the edge of the grid. What does a bump earn, and where is the "
    "agent afterwards?",
    "The bump earns R = -5 and leaves the agent where it was: s' = (4, 1). The best arrow of "
    "(4, 1) is UP into the goal, worth +100 with nothing after it, so max Q*(s', a') = 100. "
    "Fill in R + γ · max Q*(s', a') with γ = 0.9.",
    "-5 + 0.9 × 100 = 85: the bump wastes a move and 5 points, and afterwards the goal is "
    "still one move away.",
    tolerance=0.05,
)


def _first_step_learner():
    """A learner that has made the seed's first update: Q((0,0), RIGHT) = -0.1 on Simple."""
    world = _engine.presets.load("Simple")
    learner = _engine.QLearner(world.n_states, alpha=0.1, gamma=0.9)
    start, right = world.state_of(0, 0), _engine.Action.RIGHT
    next_state, reward, terminated = world.step(start, right)
    transition = (start, right, reward, next_state, terminated)  # update()'s argument order
    learner.update(*transition)
    return learner, transition


def _second_identical_update() -> float:
    learner, transition = _first_step_learner()
    return learner.update(*transition).new_q


def _lookahead_update() -> float:
    learner, transition = _first_step_learner()
    learner.q[transition[3], _engine.Action.DOWN] = 10.0
    return learner.update(*transition).new_q


# -- Lessons 5-9 ---------------------------------------------------------------------------


def _q_star(preset: str, x: int, y: int, action: str, gamma: float = 0.9, **rules) -> float:
    """Q*((x, y), action) of a preset, optionally with changed rules (slip=...)."""
    world = _engine.presets.load(preset)
    world = world.with_rules(**rules) if rules else world
    q_star = _engine.value_iteration(world, gamma=gamma)
    return float(q_star[world.state_of(x, y), _engine.Action[action]])


def _pit_probability(preset: str, x: int, y: int, action: str, slip: float) -> float:
    """The chance that ``action`` from (x, y) ends in a pit when moves slip with ``slip``."""
    world = _engine.presets.load(preset).with_rules(slip=slip)
    outcomes = world.outcomes(world.state_of(x, y), _engine.Action[action])
    return sum(p for p, s2, _, _ in outcomes if world.pits[s2])


def _epsilon_after(episodes: int, epsilon: float, decay: float, floor: float) -> float:
    learner = _engine.QLearner(1, epsilon=epsilon, epsilon_decay=decay, epsilon_min=floor)
    for _ in range(episodes):
        learner.end_episode()
    return learner.epsilon


def _td_error(old_q: float, reward: float, best_next: float, gamma: float) -> float:
    """The TD error of one Q-learning update, computed by a QLearner (states 0 -> 1)."""
    learner = _engine.QLearner(2, alpha=0.1, gamma=gamma)
    learner.q[0, 0], learner.q[1] = old_q, best_next
    return learner.update(0, 0, reward, 1, terminated=False).td_error


_add(
    "ripple-three-back",
    lambda: _q_star("Maze", 1, 4, "RIGHT"),
    "Work backwards from the goal along the bottom row, one cell at a time.",
    "RIGHT from (3, 4) enters the goal: 100. RIGHT from (2, 4) earns -1 and lands on (3, 4): "
    "-1 + 0.9 × 100 = 89. RIGHT from (1, 4) earns -1 and lands on (2, 4), whose best arrow you "
    "have just found: apply -1 + 0.9 × (that value).",
    "(3, 4): 100; (2, 4): -1 + 0.9 × 100 = 89; (1, 4): -1 + 0.9 × 89 = 79.1.",
    tolerance=0.05,
)
_add(
    "greedy-share",
    lambda: 1 - 0.3 + 0.3 / len(_engine.Action),
    "There are two ways to end up taking the best action, and exploring is one of them.",
    "With probability 1 - ε = 0.7 the agent exploits and takes the best action. With "
    "probability ε = 0.3 it explores, and a random action out of four is the best one with "
    "probability 1/4. Add the two ways: 0.7 + 0.3 × 1/4.",
    "0.7 + 0.3 × 1/4 = 0.775: exploring does not exclude the best action, so ε = 0.3 makes "
    "22.5 % of the moves something other than the best one, not 30 %.",
    tolerance=0.002,
)
_add(
    "epsilon-floor",
    lambda: _epsilon_after(60, epsilon=0.5, decay=0.95, floor=0.04),
    "Work out 0.5 × 0.95^60 and compare it with the floor.",
    "Each episode multiplies ε by 0.95, so without a floor ε would be 0.5 × 0.95^60 ≈ 0.023 "
    "after 60 episodes. Decay never takes ε below epsilon_min: which of the two does ε end at?",
    "0.5 × 0.95^60 ≈ 0.023 is below the floor, so ε stops at ε_min = 0.04 (from episode 50 on).",
)
_add(
    "slip-into-pit",
    lambda: _pit_probability("Cliff", 1, 3, "RIGHT", slip=0.2),
    "A slip goes to one of the two directions at right angles to the move. Which of those two "
    "leads into a pit?",
    "A move RIGHT slips UP or DOWN, each with probability 0.2 / 2. UP from (1, 3) lands on "
    "(1, 2), an empty cell; DOWN lands on (1, 4), a pit. Only that one slip ends the episode "
    "in a pit, so its probability is the answer.",
    "Slipping DOWN from (1, 3) lands in the pit at (1, 4): 0.2 / 2 = 0.1, on every move along "
    "that row.",
    tolerance=0.001,
)
_add(
    "reward-before-or-after",
    ("after",),
    "Could the agent have known a pit was there before it first stepped in?",
    "The agent chooses its action from its Q-values. Then the world carries the move out and "
    "answers with the next state and the reward of that move. Which comes first, the choice "
    "or the world's answer?",
    "After: the choice uses Q alone; the reward is the world's answer to the move, and it is "
    "used to update Q, which changes later choices.",
)
_add(
    "shortsighted-value",
    lambda: _q_star("Simple", 4, 1, "DOWN", gamma=0.1),
    "With γ = 0.1 every move further from the goal multiplies the future by 0.1. Start from "
    "the arrow into the goal and work backwards.",
    "DOWN from (4, 3) enters the goal: 100. DOWN from (4, 2) earns -1 and lands on (4, 3): "
    "-1 + 0.1 × 100 = 9. DOWN from (4, 1) earns -1 and lands on (4, 2): apply -1 + 0.1 × 9.",
    "(4, 3): 100; (4, 2): -1 + 0.1 × 100 = 9; (4, 1): -1 + 0.1 × 9 = -0.1. Below zero, yet "
    "about one point above the -1.11 of cells far from the goal: the goal still shows.",
    tolerance=0.005,
)
_add(
    "td-error",
    lambda: _td_error(old_q=5.0, reward=-1.0, best_next=4.0, gamma=0.9),
    "δ is the TD target minus the old estimate; the target is R + γ · max Q(s', a').",
    "The target is -1 + 0.9 × 4 = 2.6, and δ = target - Q(s, a) = 2.6 - 5.",
    "-1 + 0.9 × 4 - 5 = -2.4: negative, so the move went worse than Q(s, a) promised and the "
    "value drops (to 4.76 with α = 0.1).",
    tolerance=0.005,
)
_add(
    "edge-path-length",
    lambda: round(
        -_engine.value_iteration(_engine.presets.load("CliffWalking"), gamma=1.0).max(axis=1)[
            _engine.presets.load("CliffWalking").start
        ]
    ),
    "Count on the picture: how does the shortest path get from the start onto the row above "
    "the cliff, along it, and down onto the goal?",
    "One move up from the start onto the row above the cliff; then right along that row to "
    "the last column (the grid is 12 columns wide, so 11 moves); then one move down onto the "
    "goal. Add the three parts.",
    "1 up + 11 right + 1 down = 13 moves, each costing -1: the optimal return is -13.",
)


# -- Lessons 11-15 -------------------------------------------------------------------------


def _walk_td_target_variance() -> float:
    """The variance of TD(0)'s target from the walk's middle state, with the true values."""
    walk = _engine.presets.load("RandomWalk")
    left_or_right = np.zeros((walk.n_states, 4))
    left_or_right[:, [_engine.Action.LEFT, _engine.Action.RIGHT]] = 0.5
    values = (left_or_right * _engine.evaluate_policy(walk, left_or_right, 1.0)).sum(axis=1)
    x, y = walk.position(walk.start)
    neighbours = [walk.state_of(x - 1, y), walk.state_of(x + 1, y)]
    targets = [values[state] for state in neighbours]  # reward 0, γ = 1: the target is V(S')
    mean = sum(targets) / 2
    return float(sum((target - mean) ** 2 for target in targets) / 2)


_add(
    "walk-td-target-variance",
    _walk_td_target_variance,
    "From the middle state the walk moves left or right with 1/2 each, pays 0, and TD's target "
    "is then the value of the state it lands on. What are the two possible targets?",
    "The two targets are V(B) = 2/6 and V(D) = 4/6, each with probability 1/2. Their mean is "
    "1/2; the variance is the mean squared distance from it: ((2/6 - 1/2)² + (4/6 - 1/2)²) / 2.",
    "Both targets lie 1/6 from their mean 1/2, so the variance is (1/6)² = 1/36 ≈ 0.028: nine "
    "times less than the Monte Carlo target's 0.25 (a return of 0 or 1).",
    tolerance=0.001,
)
_add(
    "n-step-return",
    lambda: 0.0 + 0.95 * 0.0 + 0.95**2 * 1.0,
    "An n-step return adds the n rewards, the k-th discounted by γ^(k-1), then γⁿ times the "
    "estimate where it stops; here the third reward is the goal's, and a goal is worth 0 "
    "after it.",
    "G = R₁ + γR₂ + γ²R₃ with R₁ = R₂ = 0 and R₃ = 1, γ = 0.95; the episode has ended, so "
    "nothing is bootstrapped. Compute 0.95².",
    "0 + 0.95 × 0 + 0.95² × 1 = 0.9025: the goal's +1, two moves early, discounted twice.",
    tolerance=0.0005,
)
_add(
    "q-pi-left",
    lambda: float(
        _engine.evaluate_policy(_engine.GridWorld.from_text("SG"), [_engine.Action.RIGHT] * 2, 0.9)[
            0, _engine.Action.LEFT
        ]
    ),
    "Q^π(s, a) is the value of doing a once, then following π. Where does LEFT from the start "
    "take the agent, what does it cost, and what is the start worth under π afterwards?",
    "LEFT bumps into the edge: -5, and the agent stays on the start. From there π goes RIGHT "
    "into the goal: V^π(start) = 100. So Q^π(start, LEFT) = -5 + 0.9 × 100.",
    "-5 + 0.9 × 100 = 85: lower than Q^π(start, RIGHT) = 100, so improving π keeps RIGHT.",
    tolerance=0.005,
)
_add(
    "truncated-target",
    lambda: -1.0 + 0.9 * 20.0,
    "A time limit is not a goal: the agent could have gone on. Which part of the target does "
    "a real end of the episode drop, and should a time limit drop it?",
    "The target is R + γ · max Q(s', a'), and only a terminal s' (a goal or a pit) makes the "
    "second term 0. The episode was cut off, s' is an ordinary cell, so keep it: "
    "-1 + 0.9 × 20.",
    "-1 + 0.9 × 20 = 17. Treating the cut-off as an end would give -1, as if (s') were worth "
    "nothing.",
    tolerance=0.005,
)
