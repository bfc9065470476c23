"""Each lesson's closing check: one short question with the student's own numbers.

A lesson ends with three lines::

    me = lessons.variant()          # in a class: lessons.variant("your id")
    lessons.ask("check-update-rule", me)
    lessons.check("check-update-rule", ..., variant=me)

``ask`` prints the question with the numbers of the student's variant (their α, γ, ε and
rewards, and a few numbers drawn from their id for this question alone), and ``check`` grades
the answer against those numbers, with a hint and then the worked reasoning in the same
numbers. Without an id the numbers are the lesson's own, which the stored outputs show; the
answers stay out of the notebooks as for every exercise (:mod:`~qwidget.lessons.answers`). A
teacher prints a student's answers with ``python -m qwidget answers --student ID``.

Every check is registered below with :func:`_check`, in the section of its lesson: a name, the
lesson it closes, a function of the :class:`~qwidget.lessons.Variant` returning the numbers
the texts quote (``"answer"`` among them, computed by the engine where the engine can), and the
texts as ``str.format`` templates. Besides the function's numbers the templates may use the
variant's ``{alpha}``, ``{gamma}``, ``{epsilon}``, ``{step}``, ``{wall}``, ``{pit}``,
``{goal}``, ``{preset}``, ``{cliff_width}`` and ``{who}``.
"""

from __future__ import annotations

import types
import zlib

import numpy as np

from ..engine import Action, GridWorld, QLearner, evaluate_policy
from .answers import _add_varying, _solution
from .variants import Variant, variant

__all__ = ["CLOSING_CHECKS", "answer_key"]

_BY_LESSON: dict[str, str] = {}

#: The closing check of each lesson, by lesson number ("03"), read-only.
CLOSING_CHECKS = types.MappingProxyType(_BY_LESSON)


def _check(
    name: str,
    lesson: str,
    numbers,
    question: str,
    hint: str,
    worked: str,
    explanation: str = "",
    tolerance: float = 0.01,
) -> None:
    """Register lesson ``lesson``'s closing check (one per lesson)."""
    if lesson in _BY_LESSON:
        raise ValueError(f"lesson {lesson} already has a closing check, {_BY_LESSON[lesson]!r}")
    _add_varying(name, numbers, question, hint, worked, explanation, tolerance)
    _BY_LESSON[lesson] = name


def _draws(v: Variant, name: str) -> np.random.Generator:
    """A generator of this student's numbers for question ``name`` alone: the same each time,
    and independent of the other questions' draws."""
    return np.random.default_rng([v.seed, zlib.crc32(name.encode("utf-8"))])


def answer_key(student_id: str | None = None) -> str:
    """Every closing check's answer for one student, one line a lesson, for the teacher.

    Parameters
    ----------
    student_id : str, optional
        The id the student passed to ``lessons.variant``; without it the lesson's own numbers.

    Returns
    -------
    str
        Lines ``lesson  check  answer``.
    """
    chosen = variant(student_id) if student_id is not None else variant()
    lines = [f"Closing checks with {chosen.label}:"]
    for lesson, name in sorted(_BY_LESSON.items()):
        answer = _solution(name, chosen)
        shown = f"{answer:.4g}" if isinstance(answer, float) else str(answer)
        lines.append(f"  lesson {lesson}  {name:<28} {shown}")
    return "\n".join(lines)


# -- Lessons 0-5 ---------------------------------------------------------------------------


def _update_rule(v: Variant) -> dict:
    rng = _draws(v, "check-update-rule")
    target = old = 0.0
    while target == old:  # a target equal to the old value would leave nothing to compute
        old = float(rng.integers(-5, 11))
        best_next = float(rng.integers(1, 21))
        target = v.rewards.step + v.gamma * best_next
    return dict(old=old, best_next=best_next, target=target, answer=old + v.alpha * (target - old))


_check(
    "check-update-rule",
    "03",
    _update_rule,
    "The agent moves onto an empty cell (reward {step:g}). Before the move Q(s, a) = {old:g}, "
    "and the best of the four values of the cell it lands on is {best_next:g}. With α = "
    "{alpha:g} and γ = {gamma:g}, what is Q(s, a) after the update?",
    "The target is the reward plus γ times the best value of the next cell; the update moves "
    "Q(s, a) a fraction α of the way from its old value to the target.",
    "target = {step:g} + {gamma:g} × {best_next:g} = {target:.4g}; the new Q(s, a) is "
    "old + α × (target − old), with old = {old:g} and α = {alpha:g}.",
    "Q moved {alpha:g} of the way from {old:g} towards the target {target:.4g}.",
)


# -- Lessons 6-9 ---------------------------------------------------------------------------


def _explores_at_least_once(v: Variant) -> dict:
    steps = int(_draws(v, "check-exploration").integers(3, 9))
    never = (1 - v.epsilon) ** steps
    return dict(steps=steps, never=never, answer=1 - never)


_check(
    "check-exploration",
    "06",
    _explores_at_least_once,
    "An ε-greedy agent with ε = {epsilon:g} takes {steps} steps. What is the probability that "
    "it explores (rolls below ε) at least once in those {steps} steps? Give it to 3 decimals.",
    "It is easier to work out the opposite first: that it exploits on every one of the steps.",
    "Each step exploits with probability 1 − {epsilon:g}, independently of the others, so all "
    "{steps} exploit with probability (1 − {epsilon:g})^{steps} = {never:.4g}. The answer is "
    "what is left of 1.",
    "Even a small ε explores sooner or later: over enough steps, almost surely.",
    tolerance=0.001,
)


# -- Lessons 11-16 -------------------------------------------------------------------------


def _printed(answer: float, *shown: float) -> bool:
    """Whether ``answer`` reads the same as one of the numbers a question prints."""
    return any(f"{answer:.4g}" == f"{number:.4g}" for number in shown)


# The random walk's episodes from C that visit C once: the states after C, and the exit.
_WALKS = (("DE", "right"), ("BA", "left"), ("DEDE", "right"), ("BABA", "left"))


def _walk_monte_carlo(v: Variant) -> dict:
    rng = _draws(v, "check-walk-mc")
    while True:
        after, end = _WALKS[int(rng.integers(len(_WALKS)))]
        v_c, v_next = (float(x) for x in rng.integers(5, 16, size=2) / 20)
        ret = 1.0 if end == "right" else 0.0
        answer = v_c + v.alpha * (ret - v_c)
        # equal estimates would leave TD(0)'s contrasting update with nothing to do
        if v_c != v_next and not _printed(answer, v_c, v_next, v.alpha, ret):
            break
    return dict(
        walk=" → ".join("C" + after) + f" → the {end} end",
        reward=ret,
        first=after[0],
        v_c=v_c,
        v_next=v_next,
        ret=ret,
        td=v_c + v.alpha * (v_next - v_c),
        answer=answer,
    )


_check(
    "check-walk-mc",
    "11",
    _walk_monte_carlo,
    "On the random walk (γ = 1, only leaving on the right pays: +1), earlier episodes have left "
    "the estimates at V(C) = {v_c:g} and V({first}) = {v_next:g}. The next episode goes "
    "{walk} (reward {reward:g} for leaving). With α = {alpha:g}, what is V(C) after Monte "
    "Carlo's update at the end of this episode?",
    "Monte Carlo's target is the return actually collected from C to the end of the episode, "
    "not a guess: with γ = 1, add up the rewards after C.",
    "Every move inside the walk pays 0 and leaving pays {reward:g}, so the return from C is "
    "G = {ret:g}. Monte Carlo moves V(C) a fraction α = {alpha:g} of the way from {v_c:g} "
    "towards G: V(C) + α × (G − V(C)).",
    "TD(0) would have moved V(C) after the first move instead, towards 0 + V({first}) = "
    "{v_next:g}, to {td:.4g}: one step of the walk, where Monte Carlo waits for its end.",
)


def _n_step_return(v: Variant) -> dict:
    rng = _draws(v, "check-n-step-return")
    n = int(rng.integers(2, 5))
    boot = float(rng.integers(5, 41))
    rewards = sum(v.rewards.step * v.gamma**k for k in range(n))
    terms = " + ".join(
        [f"{v.rewards.step:g}"] + [f"{v.gamma:g}^{k} × ({v.rewards.step:g})" for k in range(1, n)]
    )
    return dict(
        n=n,
        boot=boot,
        terms=terms.replace("^1 ", " "),
        rewards=rewards,
        last=v.gamma**n,
        answer=rewards + v.gamma**n * boot,
    )


_check(
    "check-n-step-return",
    "12",
    _n_step_return,
    "A {n}-step Sarsa agent updates Q(S_t, A_t). Its next {n} moves each land on an empty cell "
    "and pay {step:g}; the pair it then bootstraps on has Q(S_t+{n}, A_t+{n}) = {boot:g}. With "
    "γ = {gamma:g}, what is the {n}-step return G_t:t+{n}?",
    "The n-step return adds the n rewards, each discounted once more than the one before, and "
    "then γ^n times the Q value it bootstraps on.",
    "The rewards give {terms} = {rewards:.4g}; the bootstrap term is "
    "γ^{n} × {boot:g}, with γ^{n} = {last:.4g}. Add the two.",
    "One update carries the value {boot:g} back {n} moves at once, where one-step Sarsa carries "
    "it one.",
)


def _corridor_value(v: Variant) -> dict:
    moves = int(_draws(v, "check-corridor-value").integers(3, 7))
    corridor = GridWorld.from_text("S" + "." * (moves - 1) + "G", rewards=v.rewards)
    q_pi = evaluate_policy(corridor, [Action.RIGHT] * corridor.n_states, v.gamma)
    return dict(
        corridor="S" + "." * (moves - 1) + "G",
        moves=moves,
        back=moves - 1,
        two_out=v.rewards.step + v.gamma * v.rewards.goal,
        answer=float(q_pi[corridor.start, Action.RIGHT]),
    )


_check(
    "check-corridor-value",
    "13",
    _corridor_value,
    "The corridor {corridor} has the start S at one end and the goal G at the other. The policy "
    "π always moves RIGHT, so it reaches the goal in {moves} moves. With rewards {step:g} for "
    "an empty cell and {goal:g} for the goal, and γ = {gamma:g}, what is V^π(S)?",
    "Work back from the goal with the Bellman expectation equation: with one action per state, "
    "V^π(s) = r + γ V^π(next cell), and the episode ends at the goal (its value is 0).",
    "The cell next to the goal is worth {goal:g} + γ × 0 = {goal:g}; the one two moves out "
    "{step:g} + {gamma:g} × {goal:g} = {two_out:.4g}. S is {moves} moves out: go on with "
    "V = {step:g} + {gamma:g} × V(next cell) until you reach it.",
    "V^π(S) is {back} rewards of {step:g}, each discounted once more than the one before, plus "
    "γ^{back} × {goal:g} for the goal: the expectation equation, with nothing to average over.",
)


def _truncated_update(v: Variant) -> dict:
    rng = _draws(v, "check-truncated-update")
    while True:
        old = float(rng.integers(0, 21))
        best_next = float(rng.integers(5, 31))
        target = v.rewards.step + v.gamma * best_next
        answer = old + v.alpha * (target - old)
        if target != old and not _printed(answer, old, best_next):
            break
    # The engine's own update: a time limit is no termination, so terminated=False.
    learner = QLearner(2, alpha=v.alpha, gamma=v.gamma)
    learner.q[0, Action.RIGHT], learner.q[1] = old, best_next
    answer = learner.update(0, Action.RIGHT, v.rewards.step, 1, terminated=False).new_q
    return dict(
        old=old,
        best_next=best_next,
        target=target,
        wrong=old + v.alpha * (v.rewards.step - old),
        answer=answer,
    )


_check(
    "check-truncated-update",
    "15",
    _truncated_update,
    "An episode reaches its time limit: its last move lands on an empty cell (reward {step:g}), "
    "no goal or pit, and the simulation stops there. Before the move Q(s, a) = {old:g}, and "
    "the best value of the cell it landed on is {best_next:g}. With α = {alpha:g} and "
    "γ = {gamma:g}, what is Q(s, a) after this last update, done right?",
    "Did the episode terminate or was it truncated? Only a goal or a pit drops γ max Q(s', a') "
    "from the target.",
    "The episode was truncated, so the target still bootstraps: {step:g} + {gamma:g} × "
    "{best_next:g} = {target:.4g}. Then Q(s, a) moves from {old:g} a fraction α = {alpha:g} of "
    "the way to it: old + α × (target − old).",
    "Treating the time limit as an end would have used the target {step:g} alone, and Q(s, a) "
    "would have fallen to {wrong:.4g}.",
)


def _one_over_n(v: Variant) -> dict:
    rng = _draws(v, "check-one-over-n")
    while True:
        start = float(rng.integers(-5, 6))
        best = [float(b) for b in rng.choice(np.arange(0, 31), size=3, replace=False)]
        mean = sum(best) / 3
        if start != 0 and mean not in best and best[2] != (best[0] + best[1]) / 2:
            break
    targets = [v.rewards.step + v.gamma * b for b in best]
    # The engine's 1/n step sizes: the same pair updated three times, towards cells 1, 2, 3.
    learner = QLearner(4, gamma=v.gamma, alpha_exponent=1.0)
    learner.q[0, Action.RIGHT] = start
    for cell, value in enumerate(best, start=1):
        learner.q[cell] = value
        learner.update(0, Action.RIGHT, v.rewards.step, cell, terminated=False)
    return dict(
        start=start,
        b1=best[0],
        b2=best[1],
        b3=best[2],
        t1=targets[0],
        t2=targets[1],
        t3=targets[2],
        after_two=(targets[0] + targets[1]) / 2,
        answer=float(learner.q[0, Action.RIGHT]),
    )


_check(
    "check-one-over-n",
    "16",
    _one_over_n,
    "A pair's Q(s, a) starts at {start:g} and is updated with step sizes α_n = 1/n "
    "(alpha_exponent=1): α = 1 the first time, 1/2 the second, 1/3 the third. Each time the "
    "move pays {step:g}; the best Q of the cell it lands on is {b1:g}, then {b2:g}, then "
    "{b3:g}. With γ = {gamma:g}, what is Q(s, a) after the three updates?",
    "Work out the three TD targets R + γ max Q(s', a') first, then make the updates one at a "
    "time, Q ← Q + α_n × (target − Q). What does α = 1 do to the start value?",
    "The targets are {t1:.4g}, {t2:.4g} and {t3:.4g}. The first update, with α = 1, sets Q to "
    "the first target; the second moves it half way to the second, to {after_two:.4g}; the "
    "third moves it a third of the way from there to {t3:.4g}.",
    "With α_n = 1/n, Q is the plain mean of the targets so far, and the start value is "
    "forgotten at the first update: every sample counts the same, as a mean should.",
)
