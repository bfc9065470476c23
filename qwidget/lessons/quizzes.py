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

from ..engine import Action, GridWorld, QLearner, Rewards, evaluate_policy, value_iteration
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


def _printed(answer: float, *shown: float) -> bool:
    """Whether ``answer`` reads the same as one of the numbers a question prints."""
    return any(f"{answer:.4g}" == f"{number:.4g}" for number in shown)


def _near(answer: float, shown) -> bool:
    """Whether ``answer`` is within 0.05 of one of ``shown`` in size, sign aside: close enough
    to a printed number to be mistaken for it."""
    return any(abs(abs(answer) - abs(number)) <= 0.05 for number in shown)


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


def _moves_to_goal(world) -> np.ndarray:
    """The fewest moves from each cell to a goal that enter no pit: value iteration with γ = 1
    on a copy of ``world`` where every move costs 1 and a pit far more."""
    costs = Rewards(step=-1.0, wall=-1.0, pit=-1e6, goal=-1.0)
    return -value_iteration(world.replace(rewards=costs), gamma=1.0).max(axis=1)


def _marked(world, state: int) -> str:
    """The text map of ``world`` with the cell ``state`` written as ``*``."""
    x, y = world.position(state)
    rows = str(world).splitlines()
    rows[y] = rows[y][:x] + "*" + rows[y][x + 1 :]
    return "\n".join(rows)


def _far_cell(v: Variant, name: str, fewest: int, most: int) -> tuple:
    """A cell of the student's map, not the start, ``fewest`` to ``most`` moves from the goal,
    drawn for question ``name``; with the world and every cell's moves to the goal."""
    world = v.world()
    moves = _moves_to_goal(world)
    cells = [
        s
        for s in range(world.n_states)
        if world.is_open(s)
        and not world.is_terminal(s)
        and s != world.start
        and fewest <= moves[s] <= most
    ]
    return world, moves, cells[int(_draws(v, name).integers(len(cells)))]


def _welcome_route(v: Variant) -> dict:
    world, moves, cell = _far_cell(v, "check-welcome-route", 5, 99)
    x, y = world.position(cell)
    (goal,) = np.flatnonzero(world.goal)
    gx, gy = world.position(int(goal))
    return dict(
        x=x,
        y=y,
        map=_marked(world, cell),
        dx=abs(gx - x),
        dy=abs(gy - y),
        answer=int(round(moves[cell])),
    )


_check(
    "check-welcome-route",
    "00",
    _welcome_route,
    "Your map is {preset} (S the start, G the goal, # a wall, X a pit, * your cell):\n\n{map}"
    "\n\nThe agent stands on the cell marked *, at ({x}, {y}) (x counts columns from the left, "
    "y rows from the top, both from 0). What is the smallest number of moves from there to "
    "the goal? Walls have to be walked round, and a pit would end the episode, so the route "
    "goes round pits too.",
    "Count on the printed map, one cell up, down, left or right per move, and look for the "
    "way round anything that stands between the * and the G.",
    "From ({x}, {y}) to the goal, x has to change by {dx} and y by {dy}, so no route can be "
    "shorter than {dx} + {dy} moves. If a wall or a pit blocks every route of that length, "
    "add the moves of the shortest detour round it, counted cell by cell.",
    "A planner finds the same number by itself: lesson 4 shows how.",
    tolerance=0,
)


def _rewards_episode(v: Variant) -> dict:
    rng, r = _draws(v, "check-rewards-episode"), v.rewards
    while True:
        steps, bumps = int(rng.integers(4, 13)), int(rng.integers(1, 4))
        end, last = ("the goal", r.goal) if rng.random() < 0.7 else ("a pit", r.pit)
        answer = steps * r.step + bumps * r.wall + last
        if answer not in (steps, bumps, r.step, r.wall, r.pit, r.goal):
            break
    return dict(steps=steps, bumps=bumps, end=end, last=last, answer=answer)


_check(
    "check-rewards-episode",
    "01",
    _rewards_episode,
    "Your rewards: a step onto an empty cell {step:g}, a bump into a wall or the edge {wall:g}, "
    "a pit {pit:g}, the goal {goal:g}. An episode makes {steps} moves onto empty cells and "
    "{bumps} bump(s) into a wall or the edge, and its last move enters {end}. What is the "
    "episode's total reward?",
    "Every move earns one reward, the bumps too, and the total is the plain sum of them all, "
    "the last move's included.",
    "The steps earn {steps} × ({step:g}), the bumps {bumps} × ({wall:g}), and the last move "
    "into {end} earns {last:g}: add the three.",
    "Each step and each bump took its share of what the episode ended with.",
    tolerance=0,
)


def _discounted_terms(gamma: float, rewards) -> str:
    """``(r0) + γ × (r1) + γ^2 × (r2) + ...`` with the numbers filled in."""
    terms = []
    for k, reward in enumerate(rewards):
        weight = "" if k == 0 else (f"{gamma:g} × " if k == 1 else f"{gamma:g}^{k} × ")
        terms.append(f"{weight}({reward:g})")
    return " + ".join(terms)


def _return_of_rewards(v: Variant) -> dict:
    rng, r = _draws(v, "check-return"), v.rewards
    length = int(rng.integers(3, 6))
    rewards = [r.step] * (length - 1)
    rewards[int(rng.integers(length - 1))] = r.wall  # one bump on the way
    rewards.append(r.goal)
    answer = sum(v.gamma**k * reward for k, reward in enumerate(rewards))
    shown = ", ".join(f"{reward:g}" for reward in rewards)
    terms = _discounted_terms(v.gamma, rewards)
    return dict(rewards=shown, length=length, terms=terms, answer=float(answer))


_check(
    "check-return",
    "02",
    _return_of_rewards,
    "An episode earns the rewards R_1, R_2, ... = {rewards}, in this order, the last one for "
    "entering the goal. With γ = {gamma:g}, what is its return G_0? Give it to 2 decimals.",
    "G_0 = R_1 + γR_2 + γ²R_3 + ...: each reward is weighted by γ once more than the one "
    "before it. Or go backwards with G_t = R_(t+1) + γG_(t+1), from the last reward.",
    "G_0 = {terms}: work out the powers of {gamma:g} and add the {length} terms.",
    "The goal's reward counts least of all: it comes last, discounted the most.",
)


def _bellman_value(v: Variant) -> dict:
    world, moves, cell = _far_cell(v, "check-bellman-value", 3, 5)
    x, y = world.position(cell)
    k = int(round(moves[cell]))
    q_star = value_iteration(world, gamma=v.gamma)
    terms = _discounted_terms(v.gamma, [v.rewards.step] * (k - 1) + [v.rewards.goal])
    return dict(
        x=x,
        y=y,
        k=k,
        map=_marked(world, cell),
        steps=k - 1,
        terms=terms,
        answer=float(q_star[cell].max()),
    )


_check(
    "check-bellman-value",
    "04",
    _bellman_value,
    "Your map is {preset} (S the start, G the goal, # a wall, X a pit, * your cell), with "
    "your rewards (a step {step:g}, the goal {goal:g}) and γ = {gamma:g}:\n\n{map}\n\nThe "
    "cell marked *, ({x}, {y}), is {k} moves from the goal along its shortest route. What is "
    "its optimal value V*(({x}, {y})) = max_a Q*(({x}, {y}), a)? Give it to 2 decimals.",
    "Start at the goal and walk back: the move into the goal is worth the goal's reward, and "
    "by the Bellman equation each move further back is worth a step's reward plus γ times "
    "the value of the cell it leads to.",
    "Along the route the first {steps} moves each pay {step:g} and the last pays {goal:g}, each "
    "reward discounted once more than the one before: V* = {terms}. Work out the powers and "
    "add; or start from {goal:g} at the goal and apply 'times {gamma:g}, then add {step:g}' "
    "{steps} times.",
    "Value iteration on your map gives the same number for that cell.",
)


def _repeats_to_fraction(v: Variant) -> dict:
    rng = _draws(v, "check-ripple-repeats")
    percent = int(rng.choice([60, 80, 70]))
    threshold = v.rewards.goal * percent / 100
    learner = QLearner(2, alpha=v.alpha, gamma=v.gamma, seed=0)
    updates = 0
    while learner.q[0, 0] <= threshold:  # the move into the goal, learned again and again
        learner.update(0, 0, v.rewards.goal, 1, True)
        updates += 1
    return dict(
        percent=percent,
        threshold=threshold,
        keep=1 - v.alpha,
        rest=1 - percent / 100,
        answer=updates,
    )


_check(
    "check-ripple-repeats",
    "05",
    _repeats_to_fraction,
    "A fresh agent (every Q = 0) makes the last move into the goal, reward {goal:g}, again and "
    "again, and updates that arrow each time with α = {alpha:g}. The goal ends the episode, "
    "so the target is {goal:g} every time. After how many updates is the arrow's Q first "
    "above {threshold:g}, {percent} % of the goal's reward?",
    "Each update closes the fraction α of the gap between Q and the target; after the first "
    "one Q = α × {goal:g}. What is left of the gap after each update?",
    "The gap starts at {goal:g} and every update keeps 1 − α = {keep:g} of it, so after n "
    "updates Q = {goal:g} × (1 − {keep:g}^n). Q is above {threshold:g} once {keep:g}^n is "
    "below {rest:g}: find the smallest such n.",
    "The last few percent take the longest: every update closes only a fraction of what is "
    "left, so the estimate approaches the target without ever quite reaching it.",
    tolerance=0,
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


def _bump_into_the_edge(v: Variant) -> dict:
    rng = _draws(v, "check-bump-update")
    while True:
        up = float(rng.integers(-8, 0))
        others = [float(x) for x in rng.integers(-4, 13, size=3)]
        learner = QLearner(1, alpha=v.alpha, gamma=v.gamma)
        learner.q[0] = [up, *others]
        best = float(learner.q[0].max())
        update = learner.update(0, Action.UP, v.rewards.wall, 0, False)
        answer = update.new_q
        printed = {0.0, up, *others, best, v.rewards.wall, update.target, v.alpha, v.gamma}
        if best > 0 and update.target != up and not _near(answer, printed):
            break
    down, left, right = others
    return dict(
        up=up, down=down, left=left, right=right, best=best, target=update.target, answer=answer
    )


_check(
    "check-bump-update",
    "07",
    _bump_into_the_edge,
    "The agent stands on the top edge of its map and explores: it moves UP, into the edge. "
    "The world answers with the wall reward {wall:g}, and the agent stays where it was. Before "
    "the move its Q-values there were UP {up:g}, DOWN {down:g}, LEFT {left:g}, RIGHT {right:g}. "
    "With α = {alpha:g} and γ = {gamma:g}, what is Q(s, UP) after the update?",
    "Go through the six stages of a step: which cell is s' after a bump, and whose Q-values "
    "does the target look up?",
    "After a bump s' = s, so max Q(s', ·) is the largest of the same four values, {best:g}. "
    "The target is {wall:g} + {gamma:g} × {best:g} = {target:.4g}, and the new Q(s, UP) is "
    "old + α × (target − old) with old = {up:g} and α = {alpha:g}.",
    "The wall reward existed for the agent only after the move, and all it keeps of the bump "
    "is this one number: the wall's {wall:g} plus the value of the very cell it is still in.",
)


def _decay_from_wandering(v: Variant) -> dict:
    rng = _draws(v, "check-decay-schedule")
    start = 0.8
    while True:
        decay = float(rng.choice([0.9, 0.93, 0.95, 0.97, 0.98]))
        episodes = int(rng.integers(5, 41))
        learner = QLearner(1, epsilon=start, epsilon_decay=decay, epsilon_min=v.epsilon)
        for _ in range(episodes):
            learner.end_episode()
        if learner.epsilon > v.epsilon + 0.02:  # above the floor, or the answer is printed
            break
    return dict(start=start, decay=decay, episodes=episodes, answer=learner.epsilon)


_check(
    "check-decay-schedule",
    "08",
    _decay_from_wandering,
    "An agent starts out as a wanderer, with ε = {start:g} as in experiment 2, and ends up "
    "cautious: after every episode ε is multiplied by {decay:g}, but never goes below "
    "ε = {epsilon:g}. What is ε after {episodes} episodes? Give it to 3 decimals.",
    "Lesson 6's rule: each episode multiplies ε by the decay once, and the floor only matters "
    "if the product has fallen below it.",
    "After {episodes} episodes the product is {start:g} × {decay:g}^{episodes}; compare it "
    "with the floor {epsilon:g} and keep the larger of the two.",
    "Decay lets one agent wander first and settle down later, instead of choosing one ε for "
    "the whole run.",
    tolerance=0.001,
)


def _sarsa_update(v: Variant) -> dict:
    rng = _draws(v, "check-sarsa-update")
    while True:
        old = float(rng.integers(-6, 11))
        row = [float(x) for x in rng.integers(-5, 21, size=4)]
        if len(set(row)) < 4:
            continue
        greedy = int(np.argmax(row))
        chosen = int(rng.choice([a for a in range(4) if a != greedy]))
        learner = QLearner(2, alpha=v.alpha, gamma=v.gamma, method="sarsa")
        learner.q[0, Action.RIGHT] = old
        learner.q[1] = row
        update = learner.update(0, Action.RIGHT, v.rewards.step, 1, False, next_action=chosen)
        printed = {0.0, old, *row, v.rewards.step, update.target, v.alpha, v.gamma}
        if update.target != old and not _near(update.new_q, printed):
            break
    names = {f"q_{a.name.lower()}": row[a] for a in Action}
    value = row[chosen]
    return dict(
        old=old,
        **names,
        chosen=Action(chosen).name,
        next_value=f"({value:g})" if value < 0 else f"{value:g}",
        target=update.target,
        answer=update.new_q,
    )


_check(
    "check-sarsa-update",
    "09",
    _sarsa_update,
    "A Sarsa agent moves RIGHT onto an empty cell s' (reward {step:g}); before the move "
    "Q(s, RIGHT) = {old:g}. In s' its values are UP {q_up:g}, DOWN {q_down:g}, LEFT {q_left:g}, "
    "RIGHT {q_right:g}, and its ε-greedy choice there explores: its next action a' is "
    "{chosen}. With α = {alpha:g} and γ = {gamma:g}, what is Q(s, RIGHT) after Sarsa's update?",
    "Sarsa's target bootstraps from the action the agent will actually take next, not from "
    "the best one.",
    "The target is {step:g} + {gamma:g} × Q(s', {chosen}) = {step:g} + {gamma:g} × "
    "{next_value} = {target:.4g}; the new Q(s, RIGHT) is old + α × (target − old) with "
    "old = {old:g} and α = {alpha:g}.",
    "Q-learning would have used the largest of the four values; Sarsa's exploring a' pulls "
    "the value down, which is how its own exploration enters what it learns.",
)


# -- Lessons 11-16 -------------------------------------------------------------------------


# The random walk's episodes from C that visit C once: the states after C, and the exit.
_WALKS = (("DE", "right"), ("BA", "left"), ("DEDE", "right"), ("BABA", "left"))


def _walk_monte_carlo(v: Variant) -> dict:
    rng = _draws(v, "check-walk-mc")
    while True:
        after, end = _WALKS[int(rng.integers(len(_WALKS)))]
        v_c, v_next = (float(x) for x in rng.integers(5, 16, size=2) / 20)
        ret = 1.0 if end == "right" else 0.0
        answer = v_c + v.alpha * (ret - v_c)
        # equal estimates would leave TD(0)'s contrasting update with nothing to do, and the
        # neighbour on the right (D) is estimated above C, the one on the left (B) below it,
        # as the true values 2/6, 3/6, 4/6 are
        ordered = (v_next > v_c) == (after[0] == "D")
        if v_c != v_next and ordered and not _printed(answer, v_c, v_next, v.alpha, ret):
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
