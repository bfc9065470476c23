"""Steps and cells said in words, for the widget's screen-reader (``aria-live``) region.

Every function here is pure: an engine record in, one plain sentence out, e.g.
``"step 12: from (2,1) RIGHT to (3,1), reward −1, Q 4.2 → 4.6"``. The sentence carries
what the grid and the panels show with colour and position: a slip, a bump into a wall,
a pit, the goal, the end of an episode, a person's move. The numbers are the record's own.
"""

from __future__ import annotations

from ..engine.agents import Update
from ..engine.simulation import StepRecord, Sweep
from ..engine.world import MOVES, Action, Cell, GridWorld

__all__ = ["announce", "cell_sentence", "number"]

MINUS = "\u2212"  # a real minus sign: screen readers say "minus", not "dash"


def number(value: float) -> str:
    """``value`` rounded to two decimals, trailing zeros dropped, with a real minus sign."""
    if value != value:  # NaN
        return "undefined"
    if value in (float("inf"), float("-inf")):
        return "infinite" if value > 0 else f"{MINUS}infinite"
    text = f"{round(float(value), 2):.2f}".rstrip("0").rstrip(".")
    if text in ("-0", "0", ""):
        return "0"
    return text.replace("-", MINUS)


def _cell(position: tuple[int, int]) -> str:
    return f"({position[0]},{position[1]})"


def announce(record: StepRecord | Sweep | None, world: GridWorld | None = None) -> str:
    """One sentence saying what a step (or a Bellman sweep) did.

    Parameters
    ----------
    record : StepRecord, Sweep or None
        The engine's record (``Simulation.last``); None before the first step.
    world : GridWorld, optional
        The world the step was taken in: with it a bump says whether it hit a wall or the
        edge, and a pit that sends the agent back is named.

    Returns
    -------
    str
        For example ``"step 12: from (2,1) RIGHT to (3,1), reward −1, Q 4.2 → 4.6"``.
    """
    if record is None:
        return "No step yet."
    if isinstance(record, Sweep):
        return _sweep_sentence(record, world)
    action = Action(record.action).name
    start = _cell(record.position)
    if record.choice.manual:
        head = f"step {record.step}: you moved {action} from {start}"
    else:
        head = f"step {record.step}: from {start} {action}"
    if record.slipped:
        head += f", slipped {Action(record.moved).name}"
    parts = [head + _where(record, world)]
    parts.append(f"reward {number(record.reward)}")
    parts.extend(_learning(record, world))
    if record.choice.explored:
        parts.append("a random move (ε)")
    sentence = ", ".join(parts)
    ending = _ending(record, world)
    if ending:
        sentence += f"; {ending}"
    if record.world_changed:
        sentence += "; the map changes now"
    return sentence


def _target(record: StepRecord, world: GridWorld) -> tuple[int, int] | None:
    """The cell the move went for (in the direction actually moved), or None off the grid."""
    dx, dy = MOVES[record.moved]
    x, y = record.position[0] + dx, record.position[1] + dy
    return (x, y) if 0 <= x < world.cols and 0 <= y < world.rows else None


def _where(record: StepRecord, world: GridWorld | None) -> str:
    """Where the move ended, in words: `` to (3,1)``, a bump, or a pit that sent it back."""
    end = _cell(record.next_position)
    if world is None:
        return f" to {end}" if record.next_state != record.state else f", stayed at {end}"
    target = _target(record, world)
    if target is None:
        return f", bumped into the edge, stayed at {end}"
    kind = world.cell(*target)
    if kind == Cell.WALL:
        return f", bumped into a wall, stayed at {end}"
    if kind == Cell.PIT and not record.terminated:  # pit="restart": back to the start
        return f", fell into the pit at {_cell(target)}, back to the start {end}"
    if kind == Cell.PIT:
        return f" into the pit at {end}"
    if kind == Cell.GOAL:
        return f" to the goal {end}"
    return f" to {end}"


def _learning(record: StepRecord, world: GridWorld | None) -> list[str]:
    """What Q learned: ``Q 4.2 → 4.6`` (naming the pair when it is not this step's)."""
    said = []
    if record.previous_update is not None:
        said.append("the previous move's " + _change(record.previous_update, world))
    if record.update is None:
        said.append("Q waits for the next action")
    else:
        own = (record.update.state, record.update.action) == (record.state, record.action)
        said.append(_change(record.update, world, own))
    return said


def _change(update: Update, world: GridWorld | None, own: bool = False) -> str:
    arithmetic = f"{number(update.old_q)} → {number(update.new_q)}"
    if own:
        return f"Q {arithmetic}"
    where = _cell(world.position(update.state)) if world is not None else f"state {update.state}"
    return f"Q of {where} {Action(update.action).name} {arithmetic}"


def _ending(record: StepRecord, world: GridWorld | None) -> str:
    """How the episode ended with this step, or ``""`` if it goes on."""
    total = f"total reward {number(record.episode_reward)}"
    if record.truncated:
        return f"time limit: episode {record.episode} ends after {record.step} steps, {total}"
    if not record.terminated:
        return ""
    reached = "the goal" if record.reward > 0 else "a terminal cell"
    if world is not None:
        kind = world.cell(*record.next_position)
        reached = {Cell.GOAL: "goal reached", Cell.PIT: "fell into the pit"}.get(kind, reached)
    return f"{reached}: episode {record.episode} ends, {total}"


def _sweep_sentence(sweep: Sweep, world: GridWorld | None) -> str:
    name = "Bellman optimality sweep" if sweep.kind == "optimality" else "policy evaluation sweep"
    where = _cell(world.position(sweep.state)) if world is not None else f"state {sweep.state}"
    return (
        f"{name}: largest change {number(sweep.largest_change)} at {where} "
        f"{Action(sweep.action).name}, Q {number(sweep.old_q)} → {number(sweep.new_q)}"
    )


def cell_sentence(world: GridWorld, q, x: int, y: int, agent: int | None = None) -> str:
    """The cell under the keyboard cursor in words: its kind, the agent, its four Q values.

    Parameters
    ----------
    world : GridWorld
    q : array of shape (n_states, 4)
        The Q table shown.
    x, y : int
        The cell.
    agent : int, optional
        The agent's state, to say "the agent is here".

    Returns
    -------
    str
        For example ``"(2,1) empty: Q UP 0.5, DOWN −1, LEFT 0, RIGHT 4.6"``.
    """
    state = world.state_of(x, y)
    kind = world.cell(x, y).name.lower()
    here = ", the agent is here" if agent == state else ""
    if not world.open_states[state]:
        return f"({x},{y}) {kind}{here}, no Q values"
    values = ", ".join(f"{a.name} {number(q[state, a])}" for a in Action)
    return f"({x},{y}) {kind}{here}: Q {values}"
