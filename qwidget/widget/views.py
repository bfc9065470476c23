"""The grid's views: engine state in, a :class:`~qwidget.widget.scene.Picture` out.

``w.view`` picks one. Each view is one small pure function of :class:`Sources` (the world, the
learner and, on demand, Q*) that says which four numbers every cell shows and how to colour
them; the painter draws any picture the same way, numbers and all, and sends only the cells
whose numbers changed. Adding a view is writing one such function under ``@view(name,
label)``: the trait, the dropdown and the hover line pick it up from :data:`VIEWS`. Colours
come from the tables and functions of :mod:`~qwidget.widget.scene`.

``"q"``
    What the agent has learned: Q as cyan and magenta triangles on a green and red heatmap.
``"q*"``
    The optimal values of this map, these rules and this γ, painted like Q.
``"error"``
    ``Q - Q*`` per arrow, coloured by its size on a sequential scale; cells whose greedy
    action is not optimal are outlined, and the line under the grid counts them.
``"visits"``
    How often each state and action was updated, on a log scale: what ε explored.
``"traces"``
    Sarsa(λ)'s eligibility of each state and action (see :mod:`~qwidget.widget.beyond`); the
    rules without traces show dark triangles, and the legend says why.

Q* is computed by :class:`OptimalCache` when the map, the rules or γ change, never per step.
Where it does not exist (γ = 1 with a walled-in region or a paying loop), the q* and error
views draw those cells grey and say why.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..engine.agents import QLearner
from ..engine.planning import OptimalValues, optimal_actions, optimal_values
from ..engine.world import Action, GridWorld
from . import beyond, scene
from .colours import DEFAULT, Look
from .scene import Legend, Picture

__all__ = ["Sources", "View", "VIEWS", "view", "picture", "OptimalCache", "error_summary"]


@dataclass(frozen=True)
class Sources:
    """The engine state a view may read.

    ``optimal()`` returns Q* of ``world`` with the learner's γ (an
    :class:`~qwidget.engine.planning.OptimalValues`); views that need it call it, and the
    widget's :class:`OptimalCache` answers without recomputing while nothing changed.
    ``look`` is the palette and theme to colour the picture in (``w.palette``, ``w.theme``).
    """

    world: GridWorld
    learner: QLearner
    optimal: Callable[[], OptimalValues]
    look: Look = DEFAULT


@dataclass(frozen=True)
class View:
    """A way of showing the grid: its name (``w.view``), its label in the dropdown, and the
    function that draws it."""

    name: str
    label: str
    draw: Callable[[Sources], Picture]


#: The views by name, in the dropdown's order.
VIEWS: dict[str, View] = {}


def view(name: str, label: str) -> Callable[[Callable[[Sources], Picture]], Callable]:
    """Register the decorated function as the view ``name``, shown as ``label``."""

    def register(draw: Callable[[Sources], Picture]) -> Callable[[Sources], Picture]:
        VIEWS[name] = View(name, label, draw)
        return draw

    return register


def picture(name: str, sources: Sources) -> Picture:
    """What the view ``name`` shows of ``sources``."""
    return VIEWS[name].draw(sources)


class OptimalCache:
    """Q* of the latest world and γ: computed again only when either changes.

    Worlds are immutable, so a map edit or a new rule (slip, pit) is a new world object; the
    cache compares the object itself, not its contents, which costs nothing per step.
    """

    def __init__(self) -> None:
        self._key: tuple[GridWorld, float] | None = None
        self._found: OptimalValues | None = None
        #: How many times Q* was computed (for tests and curiosity).
        self.computed = 0

    def __call__(self, world: GridWorld, gamma: float) -> OptimalValues:
        """Q* of ``world`` with discount ``gamma``, with ``±inf`` where it does not exist."""
        if self._key is None or self._key[0] is not world or self._key[1] != gamma:
            self._found = _solve(world, gamma)
            self._key = (world, gamma)
            self.computed += 1
        return self._found


def _solve(world: GridWorld, gamma: float) -> OptimalValues:
    try:
        return optimal_values(world, gamma)
    except ValueError as error:  # did not settle: show every cell as undefined, say why
        q = np.where(world.open_states[:, None], np.nan, 0.0)
        return OptimalValues(q, world.open_states.copy(), str(error))


def _where(world: GridWorld, state: int, action: int) -> str:
    x, y = world.position(int(state))
    return f"({x},{y}) {Action(int(action)).name}"


def _undefined_note(world: GridWorld, found: OptimalValues) -> str:
    cells = int(np.count_nonzero(found.infinite & world.open_states))
    return f"Q* does not exist in the {cells} grey cell{'s' if cells != 1 else ''}: {found.reason}."


def _scale(world: GridWorld, values: np.ndarray) -> float:
    return scene.colour_scale(world, np.where(np.isfinite(values), values, 0.0))


def _legend(samples, colour, scale: float, text: str) -> Legend:
    samples = tuple(sorted({float(s) for s in samples if s <= scale}))
    return Legend(samples, colour(np.array(samples), scale), text)


# -- the views ------------------------------------------------------------------------------


@view("q", "Q (learned)")
def q_view(sources: Sources) -> Picture:
    """Q, the learner's table."""
    return scene.q_picture(sources.world, sources.learner.q, look=sources.look)


@view("q*", "Q* (optimal)")
def optimal_view(sources: Sources) -> Picture:
    """Q*, by value iteration on the current map, rules and γ."""
    world, found = sources.world, sources.optimal()
    undefined = found.infinite & world.open_states
    note = (
        f"Q*: the best values of this map and these rules with γ = {sources.learner.gamma:g} "
        "(value iteration). Q-learning moves Q toward them; a step changes nothing here."
    )
    if undefined.any():
        note = _undefined_note(world, found)
    colour, heat = scene.signed_colours(sources.look)
    return Picture(
        "q*",
        found.q,
        _scale(world, found.q),
        colour,
        heat,
        greedy=found.q,
        quantity="Q*",
        undefined=undefined,
        optimal=optimal_actions(found.q),
        note=note,
        signed=True,
        look=sources.look,
    )


def error_summary(world: GridWorld, q: np.ndarray, found: OptimalValues) -> tuple[np.ndarray, str]:
    """Which cells' greedy action is not optimal, and the line that counts them.

    A cell's greedy policy is optimal when every action that ties for its best Q (ε-greedy
    picks among them at random) is one of Q*'s optimal actions. Cells without Q* are left out.
    """
    defined = world.open_states & ~found.infinite
    greedy = q == q.max(axis=1, keepdims=True)
    wrong = defined & (greedy & ~optimal_actions(found.q)).any(axis=1)
    cells = int(np.count_nonzero(defined))
    if not cells:
        return wrong, _undefined_note(world, found)
    with np.errstate(invalid="ignore"):
        size = np.where(defined[:, None] & np.isfinite(found.q), np.abs(q - found.q), -1.0)
    state, action = np.unravel_index(int(np.argmax(size)), size.shape)
    line = (
        f"greedy policy optimal in {cells - int(np.count_nonzero(wrong))} of {cells} open "
        f"cells, largest error {size[state, action]:.3g} at {_where(world, state, action)}"
    )
    if found.infinite.any():
        line += f". {_undefined_note(world, found)}"
    return wrong, line


@view("error", "error |Q − Q*|")
def error_view(sources: Sources) -> Picture:
    """``Q - Q*`` per arrow (its size coloured), and the cells whose greedy action is wrong."""
    world, q, found = sources.world, sources.learner.q, sources.optimal()
    with np.errstate(invalid="ignore"):
        errors = np.where(world.open_states[:, None], q - found.q, 0.0)
    wrong, note = error_summary(world, q, found)
    scale = _scale(world, errors)
    colour = functools.partial(scene.error_rgb, look=sources.look)
    outline = sources.look.colours.outline
    none, most = ("dark", "brightest") if sources.look.theme == "dark" else ("pale", "darkest")
    text = (
        f"Triangles: how far each learned Q is from Q*, in reward units, {none} for exact, "
        f"{most} at {scale:g} (log scale: 1, 10 and 100 evenly apart); the numbers are "
        "Q − Q*. "
        f'<span style="color:rgb{outline}">▢ Outlined</span>: cells whose greedy '
        "action is not optimal."
    )
    return Picture(
        "error",
        errors,
        scale,
        colour,
        None,
        greedy=q,
        quantity="Q − Q*",
        outlined=wrong,
        undefined=found.infinite & world.open_states,
        optimal=optimal_actions(found.q),
        note=note,
        legend=_legend([0, 0.1, 1, scale / 10, scale], colour, scale, text),
        look=sources.look,
    )


@view("visits", "visits (updates)")
def visits_view(sources: Sources) -> Picture:
    """How many updates each state and action has had."""
    world, learner = sources.world, sources.learner
    counts = np.where(world.open_states[:, None], learner.visits, 0).astype(float)
    top = float(counts.max())
    scale = scene.nice_ceiling(max(top, 10.0))  # 10, 20, 50, 100, ...: rarely new
    arrows = int(np.count_nonzero(world.open_states)) * world.n_actions
    never = arrows - int(np.count_nonzero(counts))
    note = "No updates yet: Run, Step or Train."
    if top:
        state, action = np.unravel_index(int(np.argmax(counts)), counts.shape)
        note = (
            f"updates per state and action: {int(counts.sum()):,} in all, most {int(top):,} at "
            f"{_where(world, state, action)}; {never} of {arrows} never updated"
        )
    dark = sources.look.theme == "dark"
    text = (
        "Triangles: how often each action was updated in each cell (what ε explored), "
        f"{'dark' if dark else 'pale'} for never, {'brightest' if dark else 'darkest'} at "
        f"{scale:,.0f} (log scale). Sweeps do not count."
    )
    colour = functools.partial(scene.visits_rgb, look=sources.look)
    return Picture(
        "visits",
        counts,
        scale,
        colour,
        None,
        greedy=learner.q,
        quantity="updates",
        counts=True,
        note=note,
        legend=_legend([0, 1, 10, scale / 10, scale], colour, scale, text),
        look=sources.look,
    )


@view("traces", "traces (eligibility)")
def traces_view(sources: Sources) -> Picture:
    """Sarsa(λ)'s eligibility traces: which pairs the next TD error will move, and how much."""
    return beyond.traces_picture(sources.world, sources.learner)
