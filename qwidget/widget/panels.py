"""The glass-box panels as text: statistics, action choice, Q update, log, hover, legend, the
line under the grid.

``sim.last`` and the log hold learning steps (``StepRecord``) and Bellman sweeps (``Sweep``)
alike: every panel shows either, and a step the ice moved says so ("chose RIGHT, slipped DOWN
(chance 0.05)").

Every function here is pure: engine records in, a small HTML string out, so the panels can be
tested without a browser and the widget only assigns strings to ``widgets.HTML`` values. The
numbers are the engine's own (``Choice``, ``Update``, ``StepRecord``); nothing is recomputed.
``curve_geometry`` turns the episode rewards into the learning curve's polylines.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from html import escape
from pathlib import Path

import numpy as np

from ..engine.agents import METHODS, Choice, Update
from ..engine.simulation import AVERAGE_WINDOW, Simulation, StepRecord, Sweep
from ..engine.world import Action, Cell, GridWorld
from . import glyphs, scene
from .colours import CSS as PALETTE_CSS
from .colours import DEFAULT

__all__ = [
    "CSS",
    "ARROWS",
    "number",
    "stats_html",
    "choice_html",
    "update_html",
    "log_html",
    "hover_html",
    "legend_html",
    "note_html",
    "slip_text",
    "formula_html",
    "status_html",
    "trained_message",
    "idle_message",
    "curve_geometry",
    "CurveGeometry",
    "CURVE_WINDOW",
]

ARROWS = {Action.UP: "↑", Action.DOWN: "↓", Action.LEFT: "←", Action.RIGHT: "→"}
#: Episodes the learning curve's moving average spans.
CURVE_WINDOW = 10
LOG_LINES = 12

#: The bootstrap term of each update rule, as the formula line and the Q-update panel name it.
BOOTSTRAP = {
    "q-learning": "max<sub>a'</sub> Q(s',a')",
    "sarsa": "Q(s',a')",
    "expected-sarsa": "E<sub>π</sub>[Q(s',·)]",
    "double-q": "Q<sub>B</sub>(s', argmax<sub>a'</sub> Q<sub>A</sub>(s',a'))",
    "n-step-sarsa": "Q(S<sub>t+n</sub>,A<sub>t+n</sub>)",
    "sarsa-lambda": "Q(s',a')",
    "dyna-q": "max<sub>a'</sub> Q(s',a')",
    "dyna-q+": "max<sub>a'</sub> Q(s',a')",
}


def _tool_swatches() -> str:
    """CSS that puts a small picture of each edit tool's cell before its button's word: the
    glyph the grid draws (:func:`~qwidget.widget.glyphs.svg_icon`), in the dark and the light
    theme, as an SVG image. No emoji font needed, and the button's accessible name stays
    its word ("Wall"): the picture is ``content: ""`` with a background, which is not read."""
    from urllib.parse import quote

    from .colours import look as make_look

    rules = [
        ".qw-root .qw-tool::before { content: ''; display: inline-block; width: 1.1em; "
        "height: 1.1em; margin-right: 0.35em; vertical-align: -0.2em; border-radius: 3px; "
        "background: center / contain no-repeat; box-shadow: 0 0 0 1px rgba(128, 138, 160, 0.55); }"
    ]
    for theme, scope in (("dark", ".qw-root"), ("light", ".qw-root.qw-light")):
        look = make_look("default", theme)
        kinds = {"wall": Cell.WALL, "pit": Cell.PIT, "goal": Cell.GOAL, "empty": Cell.EMPTY}
        for name, kind in kinds.items():
            svg = glyphs.svg_icon(kind, look, 18).replace(
                "<svg ", '<svg xmlns="http://www.w3.org/2000/svg" ', 1
            )
            rules.append(
                f'{scope} .qw-tool-{name}::before {{ background-image: url("data:image/svg+xml,'
                f'{quote(svg)}"); }}'
            )
        # The reward tool: an empty cell with the dark reward tag the grid draws in its corner.
        empty = "#{:02x}{:02x}{:02x}".format(*look.colours.cells[Cell.EMPTY])
        tag = "#{:02x}{:02x}{:02x}".format(*scene.REWARD_TAG_RGB)
        plus = "#{:02x}{:02x}{:02x}".format(*scene.REWARD_TEXT_RGB[1])
        svg = (
            '<svg xmlns="http://www.w3.org/2000/svg" width="18" height="18" viewBox="0 0 18 18">'
            f'<rect width="18" height="18" fill="{empty}"/>'
            f'<rect x="6" y="9" width="11" height="8" rx="1.5" fill="{tag}"/>'
            f'<path d="M11.5 10.5v5M9 13h5" stroke="{plus}" stroke-width="1.6"/></svg>'
        )
        rules.append(
            f'{scope} .qw-tool-reward::before {{ background-image: url("data:image/svg+xml,'
            f'{quote(svg)}"); }}'
        )
    return "\n".join(rules) + "\n"


#: The widget's style sheet (``widget.css`` beside this module), scoped to ``.qw-root``, with
#: the palettes' text colours and the edit tools' swatches.
CSS = (
    (Path(__file__).with_name("widget.css")).read_text(encoding="utf-8")
    + PALETTE_CSS
    + _tool_swatches()
)


def number(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals, never as ``-0.000``."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and not any(c in "123456789" for c in text) else text


def _operand(value: float, digits: int = 3) -> str:
    """``number(value)``, in parentheses when negative: ``− (-0.100)``, never ``− -0.100``."""
    text = number(value, digits)
    return f"({text})" if text.startswith("-") else text


def _signed(value: float, digits: int = 3) -> str:
    text = number(value, digits)
    if value > 0 and text != number(0.0, digits):
        return f'<span class="qw-pos">{text}</span>'
    if value < 0 and text != number(0.0, digits):
        return f'<span class="qw-neg">{text}</span>'
    return text


def _reward(value: float) -> str:
    return f"{value:g}"


def _cell(position: tuple[int, int]) -> str:
    return f"({position[0]},{position[1]})"


def _action(action: int) -> str:
    action = Action(action)
    return f"{action.name} {ARROWS[action]}"


def _card(title: str, body: str) -> str:
    return f'<div class="qw-h">{title}</div>{body}'


def stats_html(sim: Simulation) -> str:
    """Episode, step, episode reward and average reward, with ε and totals beneath."""
    rewards = sim.episode_rewards
    window = min(AVERAGE_WINDOW, len(rewards))
    average = f"{sim.average_reward():.1f}" if len(rewards) else "–"
    tiles = [
        ("Episode", f"{sim.episode}"),
        ("Step", f"{sim.step_in_episode}"),
        ("Ep. reward", f"{sim.episode_reward:g}"),
        (f"Avg of last {window}" if window else "Avg reward", average),
    ]
    cells = "".join(
        f'<div class="qw-tile"><b class="qw-num qw-stat-{i}">{escape(v)}</b>'
        f"<span>{escape(k)}</span></div>"
        for i, (k, v) in enumerate(tiles)
    )
    last = "–"
    if len(rewards):
        last = f"{rewards[-1]:g} in {int(sim.episode_lengths[-1])} steps"
    learner = sim.learner
    extra = (
        f'<div class="qw-muted" style="margin-top:5px">ε now <span class="qw-num">'
        f'{learner.epsilon:.3f}</span> · steps in all <span class="qw-num">{sim.total_steps}'
        f'</span> · last episode <span class="qw-num">{last}</span></div>'
    )
    return _card("Statistics", f'<div class="qw-tiles">{cells}</div>{extra}')


def _q_row(values: Iterable[float], best: Iterable[int] = (), taken: int | None = None) -> str:
    best = set(best)
    spans = []
    for action, value in zip(Action, values, strict=True):
        classes = []
        if action in best:
            classes.append("qw-best")
        if action == taken:
            classes.append("qw-taken")
        cls = f' class="{" ".join(classes)}"' if classes else ""
        spans.append(
            f'<span{cls}>{ARROWS[action]} <span class="qw-num">{_signed(value)}</span></span>'
        )
    return f'<div class="qw-qrow">{"".join(spans)}</div>'


def slip_text(record: StepRecord, world: GridWorld | None = None) -> str:
    """ "chose RIGHT, slipped DOWN (chance 0.05)" for a step the ice moved, else "".

    The chance is that of the outcome drawn, ``world.slip / 2`` for each perpendicular
    direction, read from ``world`` (the current one: the step's own unless the slip was
    changed since).
    """
    if not record.slipped:
        return ""
    chosen, moved = Action(record.action).name, Action(record.moved).name
    chance = ""
    if world is not None and world.n_states > record.state:
        probability = float(world.probability[record.state, record.action, record.outcome])
        chance = f" (chance {probability:.3g})" if probability > 0 else ""
    return f"chose {chosen}, slipped {moved}{chance}"


def _sweep_name(sweep: Sweep) -> str:
    if sweep.kind == "optimality":
        return "Bellman optimality sweep"
    return "policy evaluation sweep of π"


def _sweep_where(sweep: Sweep, world: GridWorld | None) -> str:
    if world is None or sweep.state >= world.n_states:
        return f"state {sweep.state} {_action(sweep.action)}"
    return f"{_cell(world.position(sweep.state))} {_action(sweep.action)}"


def choice_html(record: StepRecord | Sweep | None, world: GridWorld | None = None) -> str:
    """How the last action was chosen: the roll against ε, explore or exploit, the Q compared,
    and where the ice sent the agent instead (``world`` gives the slip's chance)."""
    title = "Action determination"
    if isinstance(record, Sweep):
        body = (
            f"<div>A {_sweep_name(record)} chooses no action and moves no agent: it backs up "
            "every state and action at once from the model (dynamic programming).</div>"
        )
        return _card(title, body)
    if record is None:
        body = (
            '<div class="qw-muted">Run or Step to see how each action is chosen '
            "(explore or exploit).</div>"
        )
        return _card(title, body)
    choice: Choice = record.choice
    if choice.manual:
        return _card(title, _manual_choice_html(record, world))
    name = _action(choice.action)
    compare = "&lt;" if choice.explored else "≥"
    verdict = "explore" if choice.explored else "exploit"
    lines = [
        f"In s = {_cell(record.position)} the agent rolled "
        f'<span class="qw-num">{choice.roll:.3f}</span> {compare} ε = '
        f'<span class="qw-num">{choice.epsilon:.3f}</span> → <b>{verdict}</b>.',
        _q_row(choice.q_values, choice.greedy, choice.action),
    ]
    best = number(max(choice.q_values))
    greedy = ", ".join(_action(a) for a in choice.greedy)
    if choice.explored:
        was = "also a best action" if choice.action in choice.greedy else "not the best action"
        lines.append(f"A random action: <b>{name}</b> ({was}; the best Q is {best}).")
    elif choice.tie:
        lines.append(
            f"Best Q = {best} is shared by {greedy}: the tie was broken at random → <b>{name}</b>."
        )
    else:
        lines.append(f"The highest Q is {best} → <b>{name}</b>.")
    slipped = slip_text(record, world)
    if slipped:
        lines.append(
            f'<span class="qw-slip">Ice: {escape(slipped)}, to {_cell(record.next_position)}</span>'
        )
    return _card(title, "".join(f"<div>{line}</div>" for line in lines))


#: What each rule learns from a person's move (the choice panel says it under the move).
MANUAL_LEARNING = {
    "q-learning": "Q-learning's target still uses max<sub>a'</sub> Q(s',a'), whatever you do "
    "next: it learns the greedy policy's values from your moves (off-policy).",
    "double-q": "Double Q-learning's target uses the other table's value of the best action in "
    "s', whatever you do next (off-policy).",
    "expected-sarsa": "Expected Sarsa's target averages Q(s',·) over the agent's own ε-greedy "
    "policy, whatever you do next.",
    "dyna-q": "Dyna-Q learns from your move as Q-learning does (max<sub>a'</sub> Q(s',a')), "
    "then plans with its model.",
    "sarsa": "Sarsa's target uses Q(s',a') of the action taken next, so it learns the values "
    "of what you do (on-policy).",
}
MANUAL_LEARNING["dyna-q+"] = MANUAL_LEARNING["dyna-q"]


def _manual_learning(record: StepRecord) -> str:
    made = record.update or record.previous_update
    method = made.method if made is not None else "sarsa"  # nothing made yet: a' awaited
    default = "The agent learns from your move by its own rule."
    return MANUAL_LEARNING.get(method, default)


def _manual_choice_html(record: StepRecord, world: GridWorld | None) -> str:
    """The action-determination panel's body for a person's move (``Simulation.move``)."""
    choice = record.choice
    name = _action(choice.action)
    best = number(max(choice.q_values))
    if choice.action in choice.greedy:
        verdict = f"{name} is a best action here (the best Q is {best})."
    else:
        greedy = ", ".join(_action(a) for a in choice.greedy)
        verdict = f"{name} is not the best action (the best Q is {best}: {greedy})."
    lines = [
        f"In s = {_cell(record.position)} <b>you chose {name}</b>: the student's move, no roll "
        f'against ε (ε = <span class="qw-num">{choice.epsilon:.3f}</span> does not apply).',
        _q_row(choice.q_values, choice.greedy, choice.action),
        verdict,
        f'<span class="qw-muted">{_manual_learning(record)}</span>',
    ]
    slipped = slip_text(record, world)
    if slipped:
        lines.append(
            f'<span class="qw-slip">Ice: {escape(slipped)}, to {_cell(record.next_position)}</span>'
        )
    return "".join(f"<div>{line}</div>" for line in lines)


def _bootstrap_label(update: Update) -> str:
    if update.method == "double-q" and update.table == "B":
        return "Q<sub>A</sub>(s', argmax<sub>a'</sub> Q<sub>B</sub>(s',a'))"
    if update.method in ("sarsa", "sarsa-lambda") and update.next_action is not None:
        return f"Q(s',a'), a' = {ARROWS[Action(update.next_action)]}"
    return BOOTSTRAP[update.method]


def _sweep_update_html(sweep: Sweep, world: GridWorld | None) -> str:
    future = (
        "max<sub>a'</sub> Q(s',a')"
        if sweep.kind == "optimality"
        else "Σ<sub>a'</sub> π(a'|s') Q(s',a')"
    )
    goal = "Q*" if sweep.kind == "optimality" else "Q<sup>π</sup>"
    rows = [
        ("Sweep", _sweep_name(sweep)),
        ("Largest |ΔQ|", f"<b>{number(sweep.largest_change)}</b>"),
        ("at (s, a)", _sweep_where(sweep, world)),
        ("Old Q(s,a)", _signed(sweep.old_q)),
        ("New Q(s,a)", _signed(sweep.new_q)),
        ("Discount γ", f"{sweep.gamma:g}"),
    ]
    table = "".join(f"<tr><td>{k}</td><td class='qw-num'>{v}</td></tr>" for k, v in rows)
    formula = (
        f"Q(s,a) ← Σ<sub>s'</sub> p(s'|s,a) [R + γ · {future}] for every s and a at once "
        f"(terminal s': R alone); repeated until the largest change is 0, Q becomes {goal}"
    )
    body = f'<table class="qw-table">{table}</table><div class="qw-formula">{formula}</div>'
    return _card("Q-update calculation", body)


def update_html(record: StepRecord | Sweep | None, world: GridWorld | None = None) -> str:
    """The last Q update: s, a, s', R, old Q, the bootstrap value, target, TD error, new Q;
    for a sweep, its largest change (``world`` names the cell)."""
    title = "Q-update calculation"
    if isinstance(record, Sweep):
        return _sweep_update_html(record, world)
    if record is None:
        body = (
            '<table class="qw-table">'
            + "".join(
                f"<tr><td>{label}</td><td class='qw-num'>–</td></tr>"
                for label in (
                    "State (s)",
                    "Action (a)",
                    "Next state (s')",
                    "Reward (R)",
                    "Old Q(s,a)",
                    "max Q(s',a')",
                    "TD target",
                    "TD error",
                    "New Q(s,a)",
                )
            )
            + '</table><div class="qw-muted" style="margin-top:4px">Waiting for a step…</div>'
        )
        return _card(title, body)
    update = record.update
    if update is None:
        return _waiting_update_html(record, world)
    future = _bootstrap_label(update)
    terminal = " <span class='qw-muted'>(s' terminal: not used)</span>" if update.terminated else ""
    table_note = f" <span class='qw-muted'>(table {update.table})</span>" if update.table else ""
    rows = [
        ("State (s)", _cell(record.position)),
        ("Action (a)", _action(update.action)),
        ("Next state (s')", _cell(record.next_position)),
        ("Reward (R)", _reward(update.reward)),
        (f"Old Q(s,a){table_note}", _signed(update.old_q)),
        (f"{future}{terminal}", _signed(update.next_value)),
        ("TD target [R + γ·future]", _signed(update.target)),
        ("TD error [target − Q]", _signed(update.td_error)),
        ("New Q(s,a)", f"<b>{_signed(update.new_q)}</b>"),
    ]
    table = "".join(f"<tr><td>{k}</td><td class='qw-num'>{v}</td></tr>" for k, v in rows)
    formula = _update_formula(update)
    body = f'<table class="qw-table">{table}</table><div class="qw-formula">{formula}</div>'
    if record.previous_update is not None:
        body += _earlier_update_html(record.previous_update, world)
    return _card(title, body)


def _update_formula(update: Update) -> str:
    """``Q(s,a) ← old + α × [R + γ × future − old] = new`` in one line."""
    if update.terminated:
        bracket = f"{_reward(update.reward)} + {update.gamma:g} × 0 (terminal)"
    else:
        bracket = f"{_reward(update.reward)} + {update.gamma:g} × {_operand(update.next_value)}"
    return (
        f"Q(s,a) ← {number(update.old_q)} + {update.alpha:g} × [{bracket} − "
        f"{_operand(update.old_q)}] = <b>{number(update.new_q)}</b>"
    )


def _earlier_update_html(update: Update, world: GridWorld | None) -> str:
    """The update of the previous move, made in this step once its a' was known."""
    where = f"state {update.state}"
    if world is not None and update.state < world.n_states:
        where = _cell(world.position(update.state))
    after = ARROWS[Action(update.next_action)] if update.next_action is not None else "?"
    return (
        f'<div class="qw-muted" style="margin-top:4px">Made now too, as a\' = {after} is known: '
        f"the waiting update of your previous move, {where} {_action(update.action)}:</div>"
        f'<div class="qw-formula qw-earlier-update">{_update_formula(update)}</div>'
    )


def _waiting_update_html(record: StepRecord, world: GridWorld | None) -> str:
    """The Q-update panel after a move whose update waits: for Sarsa, a person's next
    action; for n-step Sarsa, n moves."""
    rows = [
        ("State (s)", _cell(record.position)),
        ("Action (a)", _action(record.action)),
        ("Next state (s')", _cell(record.next_position)),
        ("Reward (R)", _reward(record.reward)),
        ("TD target", "waits"),
        ("New Q(s,a)", "waits"),
    ]
    table = "".join(f"<tr><td>{k}</td><td class='qw-num'>{v}</td></tr>" for k, v in rows)
    if record.choice.manual:
        why = (
            "This update waits for your next move: Sarsa's target R + γ·Q(s',a') needs "
            f"a', the action you take next in s' = {_cell(record.next_position)}."
        )
    else:
        why = "This move's update waits: the rule learns from later moves too."
    body = f'<table class="qw-table">{table}</table><div class="qw-waiting">{why}</div>'
    if record.previous_update is not None:
        body += _earlier_update_html(record.previous_update, world)
    return _card("Q-update calculation", body)


def log_line(record: StepRecord | Sweep, world: GridWorld | None = None) -> str:
    """One step as a short line: where, which way, where to, the reward and the new Q; or one
    sweep: which, its largest change and where. (:func:`log_html` adds a slip's line.)"""
    if isinstance(record, Sweep):
        kind = "optimality" if record.kind == "optimality" else "evaluation"
        return (
            f"DP {kind} sweep: max |ΔQ| {record.largest_change:.3g} at "
            f"{_sweep_where(record, world)}  Q={number(record.new_q)}"
        )
    how = "explore" if record.choice.explored else "exploit"
    how = "you" if record.choice.manual else how  # a person's move
    learned = "Q waits" if record.update is None else f"Q={number(record.update.new_q)}"
    end = ""
    if record.terminated:
        end = " · goal" if record.reward > 0 else " · pit"
    elif record.truncated:
        end = " · time limit"
    if record.world_changed:
        end += " · map changed"
    # n-step Sarsa's update waits for n rewards: no new Q on the first n - 1 steps.
    learned = "Q waits" if record.update is None else f"Q={number(record.update.new_q)}"
    line = (
        f"{record.episode}:{record.step:<3d} {_cell(record.position)} "
        f"{ARROWS[Action(record.action)]} {_cell(record.next_position)}  "
        f"R {_reward(record.reward):>4}  {how}  {learned}{end}"
    )
    if getattr(record.update, "differs", False):  # a student's update (student_rules)
        line += "  ≠ rule"
    return line


def _log_entry(record: StepRecord | Sweep, world: GridWorld | None) -> str:
    entry = f"<div>{escape(log_line(record, world))}</div>"
    slipped = "" if isinstance(record, Sweep) else slip_text(record, world)
    if slipped:  # a line of its own: the log is narrow
        entry += f'<div class="qw-slip">  ↳ {escape(slipped)}</div>'
    return entry


def log_html(
    records: Iterable[StepRecord | Sweep], lines: int = LOG_LINES, world: GridWorld | None = None
) -> str:
    """The last ``lines`` steps and sweeps, newest first (``world`` gives cells and chances)."""
    recent = list(records)[-lines:][::-1]
    if not recent:
        body = '<div class="qw-muted">No steps yet: Run, Step or Train.</div>'
    else:
        body = "".join(_log_entry(r, world) for r in recent)
    title = 'Action log <span class="qw-muted">· episode:step, newest first; DP = sweep</span>'

    return _card(title, f'<div class="qw-log">{body}</div>')


def _names(actions) -> str:
    return "/".join(Action(int(a)).name for a in actions)


def _picture_hover(head: str, picture: scene.Picture, state: int) -> str:
    row = picture.values[state]
    if picture.counts:
        shown = [f'<span class="qw-num">{int(v):,}</span>' for v in row]
    else:
        shown = [
            f'<span class="qw-num">{_signed(v, 2) if np.isfinite(v) else scene.short_number(v)}'
            "</span>"
            for v in row
        ]
    values = " ".join(f"{ARROWS[a]} {text}" for a, text in zip(Action, shown, strict=True))
    if picture.undefined is not None and picture.undefined[state]:
        return f"{head} · {escape(picture.quantity)}: {values} · no finite value here"
    greedy = picture.greedy[state]
    best = np.flatnonzero(greedy == greedy.max())
    label = "best" if picture.view == "q*" else "greedy"
    verdict = "no best action yet (all equal)" if len(best) == 4 else f"{label} {_names(best)}"
    if picture.optimal is not None and picture.view != "q*":
        verdict += f", optimal {_names(np.flatnonzero(picture.optimal[state]))}"
    return f"{head} · {escape(picture.quantity)}: {values} · {verdict}"


def hover_html(
    world: GridWorld,
    q: np.ndarray,
    cell: tuple[int, int] | None,
    picture: scene.Picture | None = None,
) -> str:
    """The four exact values of the hovered cell and its best action: Q, or the four numbers
    ``picture`` (a view other than Q) paints there."""
    if cell is None:
        what = "Q values" if picture is None else f"{picture.quantity} values"
        if picture is not None and picture.counts:
            what = f"counts of {picture.quantity}"
        return f'<span class="qw-muted">Hover over a cell to read its four {escape(what)}.</span>'

    x, y = cell
    kind = world.cell(x, y)
    state = world.state_of(x, y)
    head = f"<b>Cell ({x},{y})</b>"
    look = DEFAULT if picture is None else picture.look
    if (x, y) in world.cell_rewards:  # the tag on the cell, in words
        head += f" (entering it pays {world.cell_rewards[(x, y)]:+g}, its own reward)"
    if kind == Cell.WALL:
        return f"{head}: wall {glyphs.svg_icon(kind, look, 14)}, the agent cannot enter it."
    if world.is_terminal(state):
        glyph = glyphs.svg_icon(kind, look, 14)
        return f"{head}: {kind.name.lower()} {glyph}, terminal: its Q stays 0."
    if picture is not None and picture.view != "q":
        return _picture_hover(head, picture, state)
    row = q[state]
    values = " ".join(
        f'{ARROWS[a]} <span class="qw-num">{_signed(row[a], 2)}</span>' for a in Action
    )
    best = np.flatnonzero(row == row.max())
    if len(best) == len(row):
        verdict = "no best action yet (all equal)"
    else:
        names = "/".join(Action(int(a)).name for a in best)
        verdict = f"best {names}"
    return f"{head}: {values} · {verdict}"


def _triangle_svg(rgb, minus=None) -> str:
    """A legend's triangle in ``rgb``; with ``minus`` (a colour), the bar of a negative one."""
    r, g, b = (int(v) for v in rgb)
    bar = ""
    if minus is not None:
        bar = '<rect x="5" y="7" width="6" height="2" fill="rgb({},{},{})"/>'.format(*minus)
    return (
        '<svg width="16" height="12" viewBox="0 0 16 12" style="vertical-align:-1px">'
        f'<polygon points="8,0 16,12 0,12" fill="rgb({r},{g},{b})"/>{bar}</svg>'
    )


def _swatches(samples, colours, counts: bool = False, look=None) -> str:
    """The swatches of a scale; with ``look`` (a signed scale), negative ones carry the
    minus bar the grid draws on them, light on dark triangles and dark on light ones."""

    def label(value: float) -> str:
        return f"{value:,.0f}" if counts else f"{value:+g}".replace("+0", "0")

    def minus(value: float, rgb) -> tuple | None:
        if look is None or not value < 0:
            return None
        light = scene._luminance(np.asarray(rgb)) < scene.MINUS_LIGHT_BELOW
        return look.colours.light_mark if light else look.colours.dark_mark

    return "".join(
        f"<div>{_triangle_svg(rgb, minus(value, rgb))}<br>{label(value)}</div>"
        for value, rgb in zip(samples, colours, strict=True)
    )


def note_html(picture: scene.Picture | None) -> str:
    """The line under the grid: what the view adds up (the error view's count of optimal
    cells and largest error, say), or why some values do not exist."""
    if picture is None or not picture.note:
        return ""
    return f'<div class="qw-note">{escape(picture.note)}</div>'


def legend_html(scale: float, picture: scene.Picture | None = None) -> str:
    """What the cells and colours mean, with swatches computed by the scene's own functions
    (those of ``picture``'s view when it has a legend of its own)."""
    names = {
        Cell.START: "Start",
        Cell.EMPTY: "Empty",
        Cell.WALL: "Wall",
        Cell.PIT: "Pit",
        Cell.GOAL: "Goal",
    }
    look = DEFAULT if picture is None else picture.look
    colours, signs = look.colours, look.signs
    items = []
    # The glyphs as the grid draws them (shapes, no emoji font needed).
    for kind, label in names.items():
        r, g, b = colours.cells[kind]
        icon = f'<span class="qw-swatch" style="background:rgb({r},{g},{b})"></span>'
        if kind in glyphs.GLYPH_KINDS:
            icon = glyphs.svg_icon(kind, look)
        items.append(f"<span>{icon} {label}</span>")
    r, g, b = colours.trail
    items.append(f"<span>{glyphs.svg_icon('agent', look)} Agent</span>")
    items.append(
        f'<span><span class="qw-swatch" style="background:rgb({r},{g},{b});height:4px;'
        f'vertical-align:3px"></span>Path this episode</span>'
    )
    policy = "white" if look.theme == "dark" else "black"
    items.append(f"<span>▲ {policy}: greedy policy</span>")
    items.append(f'<span><span style="color:rgb{colours.dp_policy}">▲</span> DP policy π</span>')
    items.append(f'<span><span style="color:rgb{colours.slip}">━</span> a slip</span>')
    if picture is not None and picture.undefined is not None and picture.undefined.any():
        r, g, b = colours.undefined
        items.append(
            f'<span><span class="qw-swatch" style="background:rgb({r},{g},{b})"></span>'
            "no value (infinite)</span>"
        )
    head = f'<div class="qw-legend">{"".join(items)}</div>'
    if picture is not None and picture.legend is not None:
        legend = picture.legend
        signed = look if picture.signed else None
        swatches = _swatches(legend.samples, legend.colours, picture.counts, signed)
        text = f'<div class="qw-muted" style="margin-top:3px">{legend.text}</div>'
        return f'{head}<div class="qw-scale">{swatches}</div>{text}'
    samples = [-scale, -scale / 10, -1.0, -0.1, 0.0, 0.1, 1.0, scale / 10, scale]
    triangles = scene.triangle_rgb(np.array(samples), scale, look)
    swatches = _swatches(samples, triangles, look=look)
    empty = np.array(colours.cells[Cell.EMPTY])
    green = scene.heat_rgb(empty, np.array(scale), scale, look)
    red = scene.heat_rgb(empty, np.array(-scale), scale, look)
    heat = (
        f'<span class="qw-swatch" style="background:rgb{tuple(int(v) for v in green)}"></span>'
        f'max Q &gt; 0 <span class="qw-swatch" style="background:rgb'
        f'{tuple(int(v) for v in red)};margin-left:8px"></span>max Q &lt; 0'
    )
    quantity = "Q" if picture is None else escape(picture.quantity)
    plus, minus = signs.names
    shine = "Brightness" if look.theme == "dark" else "Strength of colour"
    text = (
        f'<div class="qw-muted" style="margin-top:3px">Triangles: one per action, '
        f'<span class="qw-pos">{plus} {quantity} &gt; 0</span>, <span class="qw-neg">{minus} '
        f"{quantity} &lt; 0</span> and marked with a bar ▬ (a minus sign), dim {plus} "
        f"{quantity} = 0. {shine} grows with "
        f"log(1 + |{quantity}|/0.1), full at |{quantity}| = {scale:g}, so -0.1 stays visible "
        f"beside +90. Background: {heat.replace('max Q', f'max {quantity}')}.</div>"
    )
    return f'{head}<div class="qw-scale">{swatches}</div>{text}'


def formula_html(method: str) -> str:
    """The update rule of ``method``, a one-step rule, as one line (those beyond one step:
    ``qwidget.widget.beyond.formula_html``)."""
    future = BOOTSTRAP[method]
    label = METHODS[method]
    return (
        f'<div class="qw-formula">{escape(label)}: Q(s,a) ← Q(s,a) + α · '
        f"[R + γ · {future} − Q(s,a)]</div>"
    )


def status_html(message: str = "", warn: bool = False, hint: str | None = None) -> str:
    """The status line under the controls; with no message, ``hint`` (an exercise's) or how to
    edit the map."""
    if not message and hint:
        return f'<span class="qw-muted">{escape(hint)}</span>'
    if not message:
        return (
            '<span class="qw-muted">Click cells to edit them with the chosen tool; the start '
            "cannot be changed.</span>"
        )
    cls = "qw-warn" if warn else ""
    return f'<span class="{cls}">{escape(message)}</span>'


def trained_message(episodes: int, seconds: float, stopped: bool, episode: int) -> str:
    """The status after Train N: how many episodes, how long, and where the counter is now."""
    what = "Stopped after" if stopped else "Trained"
    return f"{what} {episodes} episodes in {seconds:.2f} s; now at episode {episode}."


def idle_message(reason: str) -> str:
    """The status after a run paused by itself; ``reason`` is the runner's."""
    return (
        f"Paused: {reason}, and a run left alone would keep a CPU core busy. Press ▶ Run to go on."
    )


@dataclass(frozen=True)
class CurveGeometry:
    """The learning curve's polylines in canvas pixels, and the numbers its labels print.

    Attributes
    ----------
    raw, mean : numpy.ndarray
        ``(k, 2)`` float32 points: each episode's reward (averaged per pixel column when there
        are more episodes than columns) and the moving average.
    zero : float or None
        The y pixel of reward 0, if it is inside the plotted range.
    low, high : float
        The reward range plotted.
    episodes : int
        How many episodes the curve covers.
    marks : numpy.ndarray
        The x pixels of the vertical marks (a scheduled change of the map).
    """

    raw: np.ndarray
    mean: np.ndarray
    zero: float | None
    low: float
    high: float
    episodes: int
    marks: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.float32))


def curve_geometry(
    rewards: np.ndarray,
    box: tuple[float, float, float, float],
    window: int = CURVE_WINDOW,
    marks: Iterable[float] = (),
) -> CurveGeometry:
    """Place ``rewards`` (one per episode) in ``box`` = (left, top, width, height) pixels;
    ``marks`` are positions among the episodes (0 the first, 2.5 between the third and the
    fourth) to mark with a vertical line."""
    rewards = np.asarray(rewards, dtype=float)
    left, top, width, height = box
    n = len(rewards)
    if n == 0:
        empty = np.zeros((0, 2), dtype=np.float32)
        return CurveGeometry(empty, empty, None, 0.0, 0.0, 0)
    kernel = min(window, n)
    cumulative = np.concatenate([[0.0], np.cumsum(rewards)])
    counts = np.minimum(np.arange(1, n + 1), kernel)
    mean = (cumulative[1:] - cumulative[np.arange(1, n + 1) - counts]) / counts
    columns = int(max(1, width))
    if n > columns:
        # One point per pixel column: the mean of the episodes that fall into it.
        edges = np.linspace(0, n, columns + 1).astype(int)
        sums = np.add.reduceat(rewards, edges[:-1])
        raw = sums / np.diff(edges)
        mean = mean[edges[1:] - 1]
        xs = left + np.arange(columns) * (width / max(1, columns - 1))
    else:
        raw = rewards
        xs = left + np.arange(n) * (width / max(1, n - 1)) if n > 1 else np.array([left])
    low, high = float(min(raw.min(), mean.min(), 0.0)), float(max(raw.max(), mean.max(), 0.0))
    if high - low < 1e-9:
        high = low + 1.0

    def to_y(values: np.ndarray) -> np.ndarray:
        return top + height * (high - values) / (high - low)

    zero = float(to_y(np.array(0.0))) if low <= 0.0 <= high else None
    where = np.clip(np.asarray(list(marks), dtype=float), 0.0, n - 1)
    if n > columns:  # the episodes' columns, as the points are placed
        where = where * columns / n
    step = width / max(1, (columns if n > columns else n) - 1)
    return CurveGeometry(
        raw=np.stack([xs, to_y(raw)], axis=1).astype(np.float32),
        mean=np.stack([xs, to_y(mean)], axis=1).astype(np.float32),
        zero=zero,
        low=low,
        high=high,
        episodes=n,
        marks=(left + where * step).astype(np.float32),
    )
