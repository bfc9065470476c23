"""What the rules beyond one step add to the widget, as data and text; no widget library.

The engine's n-step Sarsa, Sarsa(λ) and Dyna-Q/Q+ (``qwidget.engine.agents``) keep more than
Q between steps, and their records say what each step did with it. This module turns that
into what the widget shows:

- which of the parameters ``n_step``, ``lam``, ``planning_steps`` and ``kappa`` a rule uses
  (:func:`uses`), so its controls appear only then;
- the panels' words: the rule's formula, and the Q-update card of a step ("δ = 0.350 applied
  to 12 pairs (largest trace 1.0)", "50 planning updates, largest change 0.800", which earlier
  step's pair an n-step update is for);
- the ``"traces"`` view's picture (each arrow's eligibility), registered in
  :mod:`~qwidget.widget.views`;
- the pairs Dyna planned from in the last step, as triangles the grid outlines for that frame;
- for a world that changes on a schedule: when it will change, and where the learning curve
  marks each change.

Every function reads engine state and records only; nothing is recomputed that a record holds.
"""

from __future__ import annotations

from html import escape

import numpy as np

from ..engine.agents import ALL_METHODS, BEYOND_ONE_STEP, RULE_PARAMETERS, TRACE_CUTOFF, Update
from ..engine.simulation import Simulation, StepRecord
from ..engine.world import GridWorld
from . import panels, scene
from .scene import Legend, Picture

__all__ = [
    "PARAMETERS",
    "uses",
    "formula_html",
    "update_html",
    "traces_picture",
    "trace_rgb",
    "planned_pairs",
    "planned_triangles",
    "PLANNED_RGB",
    "schedule_html",
    "change_episodes",
    "parameter_message",
]

#: The parameters only some rules use, with the symbol their control shows and what they do.
PARAMETERS = {
    "n_step": ("n", "n-step Sarsa's n: how many rewards a return sums before it bootstraps"),
    "lam": ("λ", "Sarsa(λ)'s λ: how slowly a trace fades (0 is one-step Sarsa)"),
    "planning_steps": ("plan", "Dyna: simulated updates from the model after each real step"),
    "kappa": ("κ", "Dyna-Q+'s bonus weight: κ√τ for a pair not tried for τ steps"),
}

#: The outline of a pair Dyna planned from in the last step.
PLANNED_RGB = (190, 255, 90)
#: The traces view's scale, dark (no trace) to bright (just taken): a trace is in [0, 1].
TRACE_STOPS = (
    (0.00, (24, 28, 38)),
    (0.30, (34, 96, 70)),
    (0.65, (96, 196, 92)),
    (1.00, (236, 255, 160)),
)

#: What each scheduled preset's change is, in the present and the past tense.
CHANGE_WORDS = {
    "BlockingMaze": ("the gap in the wall moves", "the gap in the wall moved"),
    "ShortcutMaze": ("a shortcut opens in the wall", "a shortcut opened in the wall"),
}
_MAP_CHANGES = ("the map changes", "the map changed")


def uses(method: str) -> tuple[str, ...]:
    """The parameters among ``n_step``, ``lam``, ``planning_steps`` and ``kappa`` that
    ``method`` uses (none for the one-step rules)."""
    return tuple(name for name, methods in RULE_PARAMETERS.items() if method in methods)


# -- the panels ------------------------------------------------------------------------------

_FORMULAS = {
    "n-step-sarsa": (
        "Q(S<sub>t</sub>,A<sub>t</sub>) ← Q + α · [G − Q], G = R<sub>t+1</sub> + γR<sub>t+2"
        "</sub> + … + γ<sup>n−1</sup>R<sub>t+n</sub> + γ<sup>n</sup> Q(S<sub>t+n</sub>,A<sub>"
        "t+n</sub>)"
    ),
    "sarsa-lambda": (
        "δ = R + γ · Q(s',a') − Q(s,a); z(s,a) ← 1; every pair: Q ← Q + α · δ · z, then z ← γλ · z"
    ),
    "dyna-q": (
        "Q(s,a) ← Q(s,a) + α · [R + γ · max<sub>a'</sub> Q(s',a') − Q(s,a)], then the same "
        "from pairs the model has seen"
    ),
    "dyna-q+": (
        "Q(s,a) ← Q(s,a) + α · [R + γ · max<sub>a'</sub> Q(s',a') − Q(s,a)], then planning "
        "with R + κ√τ for a pair not tried for τ steps"
    ),
}
#: The planning outline's key, after Dyna's formula.
_OUTLINE_KEY = (
    f' <span style="color:rgb{PLANNED_RGB}">△</span> outlined: the pairs planned from in '
    "the last step"
)


def formula_html(method: str) -> str:
    """The update rule of ``method`` as one line (the one-step rules' as the panels write)."""
    if method not in BEYOND_ONE_STEP:
        return panels.formula_html(method)
    key = _OUTLINE_KEY if method in RULE_PARAMETERS["planning_steps"] else ""
    label = escape(ALL_METHODS[method])
    return f'<div class="qw-formula">{label}: {_FORMULAS[method]}{key}</div>'


def _where(world: GridWorld, state: int, action: int) -> str:
    return f"{panels._cell(world.position(state))} {panels._action(action)}"


def _line(text: str, cls: str = "qw-rule-line") -> str:
    return f'<div class="{cls}">{text}</div>'


def trace_sentence(update: Update) -> str:
    """``δ = 0.350 applied to 12 pairs (largest trace 1.0)``: a Sarsa(λ) update in words."""
    pairs = update.pairs_updated
    return (
        f"δ = {panels.number(update.td_error)} applied to {pairs} pair{'s' if pairs != 1 else ''}"
        f" (largest trace {update.largest_trace:.1f})"
    )


def planning_sentence(update: Update, world: GridWorld) -> str:
    """``50 planning updates, largest change 0.800 at (3,2) RIGHT →``: Dyna's planning."""
    planning = update.planning
    if planning is None or not planning.updates:
        return "no planning updates (planning steps = 0: this is Q-learning)"
    plural = "s" if planning.updates != 1 else ""
    if planning.largest_change == 0:
        return (
            f"{planning.updates} planning update{plural}, none changed Q (each target "
            "equalled the value it had)"
        )
    at = planning.largest_at
    where = _where(world, planning.states[at], planning.actions[at])
    return (
        f"{planning.updates} planning update{plural}, largest change "
        f"{panels.number(planning.largest_change)} at {where}"
    )


def _power(power: int) -> str:
    return "" if power == 1 else f"<sup>{power}</sup>"


def _n_step_line(update: Update, record: StepRecord, world: GridWorld) -> str:
    """Which earlier step's pair ``update`` is for, and the return it used."""
    taken = record.step - update.horizon + 1
    ago = update.horizon - 1
    when = "this step's own pair" if ago == 0 else f"taken {ago} step{'s' if ago != 1 else ''} ago"
    gamma = f"{update.gamma:g}"

    def discounted(power: int, value: str) -> str:
        return value if power == 0 else f"{gamma}{_power(power)}·{value}"

    rewards = " + ".join(
        discounted(k, panels._reward(r) if r >= 0 else f"({panels._reward(r)})")
        for k, r in enumerate(update.rewards or (update.reward,))
    )
    if update.terminated:
        future = " (then terminal)"
    else:
        future = f" + {discounted(update.horizon, panels._operand(update.next_value))}"
    return (
        f"Step {taken}'s pair <b>{_where(world, update.state, update.action)}</b> ({when}): "
        f"G = {rewards}{future} = {panels.number(update.target)}; Q "
        f"{panels.number(update.old_q)} → <b>{panels.number(update.new_q)}</b>"
    )


def _n_step_html(sim: Simulation, record: StepRecord, world: GridWorld) -> str:
    learner = sim.learner
    n = learner.n_step
    lines = [
        f"In s = {panels._cell(record.position)} the agent took {panels._action(record.action)}"
        f" to {panels._cell(record.next_position)} for R = {panels._reward(record.reward)}."
    ]
    updates = tuple(u for u in (record.update, *record.more_updates) if u is not None)
    if not updates:
        waiting = len(learner.waiting_moves)
        # The n this episode's updates were set up with: a new n_step waits for the next.
        n = learner._n_in_force
        more = n - waiting
        moves = "1 move waits for its" if waiting == 1 else f"{waiting} moves wait for their"
        lines.append(
            f"n = {n}: no update yet. {moves} return; the oldest is updated after {more} more "
            f"reward{'s' if more != 1 else ''}."
        )
    else:
        if record.done and len(updates) > 1:
            lines.append(
                f"The episode ended: the {len(updates)} waiting pairs are updated with "
                "shortened returns."
            )
        else:
            lines.append(f"n = {n}: this step's reward completes the return of an earlier pair.")
        lines.extend(_n_step_line(update, record, world) for update in updates)
    body = "".join(_line(text) for text in lines)
    return panels._card("Q-update calculation", f'<div class="qw-rules">{body}</div>')


def update_html(sim: Simulation, world: GridWorld | None = None) -> str:
    """The Q-update card for ``sim.last``: the panels' table for the one-step rules and
    sweeps; for Sarsa(λ) and Dyna the same table and a line on the traces or the planning;
    for n-step Sarsa which earlier step's pair was updated, or how long the update waits."""
    world = sim.world if world is None else world
    record, method = sim.last, sim.learner.method
    if not isinstance(record, StepRecord) or method not in BEYOND_ONE_STEP:
        return panels.update_html(record, world)
    if method == "n-step-sarsa":
        return _n_step_html(sim, record, world)
    update = record.update
    if update is None or update.method != method:  # a record from before the rule changed
        return panels.update_html(record, world)
    card = panels.update_html(record, world)
    if update.largest_trace is not None:
        decay = update.gamma * sim.learner.lam
        extra = (
            f"{trace_sentence(update)}; then every trace × γλ = {decay:.3g} (traces below "
            f"{TRACE_CUTOFF:g} are dropped)."
        )
    else:
        extra = f"Then {planning_sentence(update, world)}, outlined on the grid."
        if update.planning is not None and update.planning.updates:
            seen = len(sim.learner.model)
            extra += f" The model holds the {seen} pair{'s' if seen != 1 else ''} seen so far."
    return card + _line(extra, "qw-rule-line qw-formula")


# -- the traces view -------------------------------------------------------------------------


def trace_rgb(values: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """The colour of each eligibility trace: dark for none, bright green-yellow for 1."""
    return scene.sequential_rgb(np.asarray(values, dtype=float) / scale, TRACE_STOPS)


def traces_picture(world: GridWorld, learner) -> Picture:
    """Sarsa(λ)'s eligibility of each state and action, or, for the rules without traces,
    an all-dark picture whose note and legend say there are none."""
    method = learner.method
    traces = np.where(world.open_states[:, None], learner.traces, 0.0)
    if method == "sarsa-lambda":
        active = learner.active_traces
        decay = learner.gamma * learner.lam
        note = (
            f"{active} pair{'s' if active != 1 else ''} with a trace: the next TD error δ moves "
            f"each by α · δ · trace; every step the traces fade by γλ = {decay:.3g}."
            if active
            else "No traces yet: they start at each episode's first step."
        )
        text = (
            "Triangles: each action's eligibility trace now, dark for none, brightest at 1. "
            "The pair just taken had 1 when the step's δ was applied, and every trace has "
            "faded by γλ since: the brightest shows γλ, older pairs less."
        )
    else:
        note = (
            f"{ALL_METHODS[method]} keeps no eligibility traces: only Sarsa(λ) does (choose it "
            "in the Algorithm menu)."
        )
        text = f"No traces: {escape(ALL_METHODS[method])} has none, so every triangle is dark."
    samples = (0.0, 0.25, 0.5, 0.75, 1.0)
    return Picture(
        "traces",
        traces,
        1.0,
        trace_rgb,
        None,
        greedy=learner.q,
        quantity="trace",
        note=note,
        legend=Legend(samples, trace_rgb(np.array(samples)), text),
    )


# -- Dyna's planning on the grid ---------------------------------------------------------------


def planned_pairs(sim: Simulation) -> np.ndarray:
    """``(k, 2)`` the distinct ``(state, action)`` pairs Dyna planned from in the last step
    (none after a sweep, for another rule, or with 0 planning steps)."""
    record = sim.last
    planning = record.planning if isinstance(record, StepRecord) else None
    if planning is None or not planning.updates:
        return np.zeros((0, 2), dtype=np.intp)
    pairs = np.array([planning.states, planning.actions], dtype=np.intp).T
    return np.unique(pairs, axis=0)


def planned_triangles(grid: scene.Layout, pairs: np.ndarray) -> np.ndarray:
    """``(k, 3, 2)`` float32 the triangles of ``pairs`` (``planned_pairs``), to outline."""
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    return grid.triangles[pairs[:, 0], pairs[:, 1]].astype(np.float32)


# -- worlds that change ------------------------------------------------------------------------


def _change_words(sim: Simulation) -> tuple[str, str]:
    return CHANGE_WORDS.get(sim.schedule[0][1].name, _MAP_CHANGES)


def schedule_html(sim: Simulation) -> str:
    """When a scheduled world changes next ("the gap in the wall moves at step 1,000, in 234
    steps"), or when it last changed; empty for a world without a schedule."""
    if sim.schedule is None:
        return ""
    now, past = _change_words(sim)
    upcoming = sim.next_change
    if upcoming is not None:
        steps = upcoming[0]
        left = steps - sim.total_steps
        text = f"⇄ {now} at step {steps:,}, in <b>{left:,}</b> step{'s' if left != 1 else ''}"
    else:
        steps = max(step for step, _ in sim.schedule)
        text = f"⇄ {past} at step {steps:,}; the map stays as it is now"
    return f'<div class="qw-schedule qw-muted" style="margin-top:4px">{text}</div>'


def change_episodes(sim: Simulation) -> tuple[float, ...]:
    """Where the learning curve marks each change of the schedule that has happened: the
    position among the episodes it shows, counted from 0 (``3``: during the fourth episode,
    ``3.5``: right after it).

    The change falls in the episode during which ``total_steps`` reached its step count,
    found from the episodes' lengths; the steps of an episode Reset Agent interrupted are
    not among them, so after one the mark may sit a little late. A change in the episode
    under way is marked after the last finished one; one in an episode older than the
    curve's history is not marked.
    """
    if sim.schedule is None:
        return ()
    lengths = np.asarray(sim.episode_lengths, dtype=np.int64)
    # The steps taken before the first episode the history holds.
    before = sim.total_steps - sim.step_in_episode - int(lengths.sum())
    ends = before + np.cumsum(lengths)  # the step count at the end of each episode shown
    marks = []
    for steps, _ in sim.schedule[1:]:
        if steps > sim.total_steps or steps <= before:
            continue
        index = int(np.searchsorted(ends, steps))  # the first episode ending at or after it
        if index >= len(ends) or ends[index] == steps:
            marks.append(index - 0.5 if index >= len(ends) else index + 0.5)
        else:
            marks.append(float(index))
    return tuple(marks)


def parameter_message(name: str, value: object, sim: Simulation) -> str:
    """The status line after ``name`` changed to ``value``: whether the rule in use takes it
    now, later (a new n once no update waits) or not at all."""
    method = sim.learner.method
    symbol = PARAMETERS[name][0]
    if method not in RULE_PARAMETERS[name]:
        users = " and ".join(ALL_METHODS[m] for m in RULE_PARAMETERS[name])
        return f"{symbol} = {value:g} is kept for {users}; {ALL_METHODS[method]} does not use it."
    if name == "n_step" and sim.learner.waiting_moves:
        return f"n = {value}: applies from the next episode (updates of this one are waiting)."
    return f"{symbol} = {value:g}: applies from the next step; what was learned is kept."
