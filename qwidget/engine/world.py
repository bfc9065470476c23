"""The gridworld: cells, rules and the transition table every other part reads.

The dynamics are data. A :class:`GridWorld` builds, once, for every state ``s`` and action ``a``
up to three outcomes (the intended move and the two perpendicular slips) with their probability,
next state, reward and termination flag. :meth:`GridWorld.step` and :meth:`GridWorld.outcomes`
only look them up, and so do planning and the vectorised batch trainer.

The tables come twice: as read-only numpy arrays of shape ``(n_states, 4, 3)`` (``next_state``,
``reward``, ``done``, ``probability``, ``cumulative``) for the code that works on whole tables,
and as nested Python lists (``transitions[s][a][k] = (next_state, reward, terminated)`` and
``slip_edges[s][a]``) for the loops that read one entry at a time, where indexing a list is
several times cheaper than indexing an array.

Coordinates are ``(x, y)``: ``x`` is the column counted from the left, ``y`` the row counted from
the top. A state is the integer ``y * cols + x``.

Rewards are paid for *entering* a cell: :class:`Rewards` gives one per kind of cell, and
``cell_rewards`` overrides it for single cells (two goals worth +1 and +10, a start that pays on
a return). A world can also carry two suggestions that are not rules of its dynamics,
``max_steps`` and ``gamma``: the episode length and the discount a lesson on this map should
use. ``Simulation`` and ``train_batch`` take them when they are not given; the tables ignore them.

Map files
---------
A teacher can write a world by hand in a map file, which ``GridWorld.load_map(path)`` reads and
``world.save_map(path)`` writes (``from_map_text`` and ``to_map_text`` do the same with a
string). It is UTF-8 text: a header of ``setting: value`` lines, then a line ``map:`` and the
grid in the characters of ``from_text``. This is Berkeley CS188's discount grid::

    # Two exits beside a cliff: which one is worth the walk?
    name: DiscountGrid
    rewards: step=0 wall=0 pit=-10 goal=10
    reward (2, 2): 1
    slip: 0.2
    pit: terminal
    max_steps: 100
    gamma: 0.9
    map:
    .....
    .#...
    .#G#G
    S....
    XXXXX

The settings, each at most once, in any order, every one optional:

``name: text``
    A label for the world, on one line.
``rewards: step=-1 wall=-5 pit=-100 goal=100``
    What entering each kind of cell pays (``wall``: bumping into a wall or the edge), as
    ``name=value`` pairs; a reward left out keeps its default, the one shown here. A pair
    ``noise=0.5`` adds N(0, 0.5²) noise to every reward paid (see ``Rewards``).
``reward (x, y): value``
    What entering the cell in column ``x``, row ``y`` pays (both from 0, rows from the top),
    in place of its kind's reward; one line per cell, on any cell but a wall.
``slip: 0.2``
    The probability that a move goes to one of the two perpendicular directions instead.
    Default 0.
``pit: terminal`` or ``pit: restart``
    A pit ends the episode, or sends the agent back to the start. Default ``terminal``.
``max_steps: 100`` and ``gamma: 0.9``
    The suggestions described above (``world.max_steps``, ``world.gamma``).

In the header, lines starting with ``#`` are comments and blank lines are skipped; in the map
``#`` is a wall, so the map has no comments. Numbers are decimals (``-0.04``, ``1e-3``) or
fractions (``2/3``). A bad file raises a ``ValueError`` naming the file, the line and what is
allowed there.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from enum import IntEnum
from pathlib import Path
from types import MappingProxyType

import numpy as np

from . import checks, files

__all__ = [
    "Action",
    "Cell",
    "GridWorld",
    "Rewards",
    "MOVES",
    "DIRECTIONS",
    "PIT_MODES",
    "DEFAULT_MAX_STEPS",
    "parse_action",
]


class Action(IntEnum):
    """The four moves, in the order the Q table stores them."""

    UP = 0
    DOWN = 1
    LEFT = 2
    RIGHT = 3

    @property
    def arrow(self) -> str:
        """The arrow glyph of this action."""
        return "↑↓←→"[self]

    @property
    def perpendicular(self) -> tuple[Action, Action]:
        """The two directions a slip can send this move to."""
        if self in (Action.UP, Action.DOWN):
            return (Action.LEFT, Action.RIGHT)
        return (Action.UP, Action.DOWN)


#: (dx, dy) of each action, indexed by ``Action``; y grows downwards.
MOVES: tuple[tuple[int, int], ...] = ((0, -1), (0, 1), (-1, 0), (1, 0))

#: ``DIRECTIONS[action][k]``: the direction moved by outcome ``k`` of ``action`` (0 the
#: intended move, 1 and 2 the perpendicular slips), the order of the transition tables.
DIRECTIONS: tuple[tuple[int, int, int], ...] = ((0, 2, 3), (1, 2, 3), (2, 0, 1), (3, 0, 1))

#: What a pit does: end the episode, or send the agent back to the start and go on.
PIT_MODES = ("terminal", "restart")


def parse_action(action: object) -> int:
    """An action from an ``Action``, its number or its name (``"RIGHT"``, case ignored).

    Raises
    ------
    ValueError
        If ``action`` names no action; the message lists the valid ones.
    """
    if isinstance(action, str) and action.strip().upper() in Action.__members__:
        return int(Action[action.strip().upper()])
    if checks.is_int(action) and 0 <= action < len(Action):
        return int(action)
    names = ", ".join(f"{a.name} ({a.value})" for a in Action)
    raise ValueError(f"unknown action {action!r}; the actions are {names}")


class Cell(IntEnum):
    """The kinds of cell, with the character each has in a text map."""

    EMPTY = 0
    START = 1
    WALL = 2
    PIT = 3
    GOAL = 4

    @property
    def char(self) -> str:
        """The character that stands for this cell in a text map."""
        return _CHARS[self]

    @classmethod
    def parse(cls, value: Cell | str | int) -> Cell:
        """Read a cell from a ``Cell``, its name (``"wall"``), its map character or its number.

        Raises
        ------
        ValueError
            If ``value`` names no cell.
        """
        if isinstance(value, Cell):
            return value
        if isinstance(value, str):
            key = value.strip()
            if key.upper() in cls.__members__:
                return cls[key.upper()]
            if key in _FROM_CHAR:
                return _FROM_CHAR[key]
        elif (
            isinstance(value, (int, np.integer))
            and not isinstance(value, bool)
            and 0 <= int(value) < len(cls)
        ):
            return cls(int(value))
        allowed = ", ".join(c.name.lower() for c in cls)
        raise ValueError(f"unknown cell type {value!r}; allowed: {allowed}")


_WALL, _PIT, _GOAL = int(Cell.WALL), int(Cell.PIT), int(Cell.GOAL)

#: What ``GridWorld.replace`` can change besides the cells: the rules, the name, and the two
#: suggestions (``max_steps``, ``gamma``). The name and the suggestions are labels: worlds that
#: differ only in them are equal.
_RULES = ("rewards", "slip", "pit", "name", "cell_rewards", "max_steps", "gamma")

#: The episode length used when neither the caller nor the world says (the seed's 100 steps).
DEFAULT_MAX_STEPS = 100

_CHARS = {Cell.EMPTY: ".", Cell.START: "S", Cell.WALL: "#", Cell.PIT: "X", Cell.GOAL: "G"}
# Gymnasium's FrozenLake maps use F (frozen) and H (hole); accept them so its maps read as-is.
_FROM_CHAR = {c: cell for cell, c in _CHARS.items()} | {"F": Cell.EMPTY, "H": Cell.PIT}
#: What an error about a map character lists as allowed (map files say the same).
MAP_CHARACTERS = "S (start), . (empty), # (wall), X (pit), G (goal)"


#: The largest reward magnitude a world accepts: far beyond any lesson, and far below where
#: episode sums and Q values could overflow to infinity (and then turn into NaN).
REWARD_LIMIT = 1e9


@dataclass(frozen=True)
class Rewards:
    """What each kind of move earns.

    Parameters
    ----------
    step : float
        Moving into an empty or start cell (the step cost).
    wall : float
        Bumping into a wall or the edge of the grid; the agent stays where it is.
    pit : float
        Falling into a pit.
    goal : float
        Reaching a goal.
    noise : float
        The standard deviation σ ≥ 0 of the noise on every reward paid: each move earns its
        reward above plus a fresh draw from N(0, σ²) (``Simulation`` draws it from a seeded
        stream of its own). The numbers above stay the *expected* rewards, which is what the
        transition tables hold and planning (``value_iteration``, ``evaluate_policy``) uses.
        0 (the default) pays the rewards exactly.
    """

    step: float = -1.0
    wall: float = -5.0
    pit: float = -100.0
    goal: float = 100.0
    noise: float = 0.0

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if field.name == "noise":
                checked = checks.at_least("noise", value, 0.0)
                checked = _reward("noise", checked)
            else:
                checked = _reward(field.name, value)
            object.__setattr__(self, field.name, checked)

    def __repr__(self) -> str:
        # As ``as_dict``: noise-free rules read as they always did.
        fields_text = ", ".join(f"{name}={value!r}" for name, value in self.as_dict().items())
        return f"Rewards({fields_text})"

    def as_dict(self) -> dict[str, float]:
        """The rewards as a plain dictionary (for JSON); ``Rewards(**as_dict())`` is equal.

        ``noise`` is listed only when it is not 0, so noise-free rules are written as they
        always were (saved files and map files of such worlds are unchanged).
        """
        values = {field.name: getattr(self, field.name) for field in fields(self)}
        if values["noise"] == 0.0:
            del values["noise"]
        return values


def _reward(name: str, value: object) -> float:
    """``value`` as a float if it is a finite number within ``REWARD_LIMIT`` of zero."""
    result = checks.finite(name, value)
    if abs(result) > REWARD_LIMIT:
        raise ValueError(
            f"{name} must be between {-REWARD_LIMIT:g} and {REWARD_LIMIT:g}, got {value!r}"
        )
    return result


class GridWorld:
    """A rectangular grid the agent crosses from its start to a goal.

    Description
        Each cell is empty, the start, a wall, a pit or a goal. The agent moves one cell up,
        down, left or right per step. With probability ``slip`` the move goes to one of the two
        perpendicular directions instead (half the probability each).
    Action space
        ``Action.UP, DOWN, LEFT, RIGHT`` = 0, 1, 2, 3.
    Observation space
        The state ``y * cols + x`` of the agent's cell, ``0 <= state < rows * cols``.
    Starting state
        The single start cell.
    Reward
        ``rewards.step`` for moving into an empty or start cell, ``rewards.wall`` for bumping
        into a wall or the edge (the agent stays), ``rewards.pit`` for a pit and
        ``rewards.goal`` for a goal; a cell listed in ``cell_rewards`` pays its own reward
        instead (``world.cell_reward(x, y)`` reads what entering any cell pays).
    Episode end
        Reaching a goal ends the episode. A pit ends it when ``pit="terminal"``; with
        ``pit="restart"`` the agent is put back on the start and the episode goes on (as in
        Sutton & Barto's cliff walking).

    Parameters
    ----------
    cells : sequence of sequences of Cell, str or int
        The grid, row by row from the top.
    rewards : Rewards, optional
        The reward of each kind of move.
    slip : float, optional
        Probability in ``[0, 1]`` that a move slips to a perpendicular direction.
    pit : {"terminal", "restart"}, optional
        What a pit does.
    name : str, optional
        A label for the world (the preset's name, for instance).
    cell_rewards : dict of (x, y) to float, optional
        The reward for entering single cells, in place of their kind's reward in ``rewards``.
        Any cell but a wall can have one (a wall is never entered: bumping into it pays
        ``rewards.wall``). A goal or a pit keeps its rule (it ends the episode, or a restart
        pit sends the agent back to the start) and pays its own reward on the way in.
    max_steps : int, optional
        A suggested episode length for this map: ``Simulation`` and ``train_batch`` use it
        when they are given none. A label, not a rule: it changes no table, nor equality.
    gamma : float, optional
        A suggested discount in ``[0, 1]`` for this map (a textbook's γ, say): ``Simulation``
        gives it to the learner it makes when given none, and ``train_batch`` uses it when
        given no ``gamma``. A label like ``max_steps``.
    gym_actions : sequence of Action, optional
        The action order of the Gymnasium environment this world came from
        (``GridWorld.from_gymnasium`` sets it): ``gym_actions[i]`` is the ``Action`` that
        Gymnasium numbers ``i``, so a Q table in Gymnasium's order can be read
        (``qwidget.engine.gymnasium_maps.to_qwidget_order``). ``None`` for other worlds. A label:
        it changes no table, nor equality; ``replace`` and copies keep it.

    Raises
    ------
    ValueError
        If the grid is empty or ragged, names an unknown cell, has no start or more than one,
        or has no goal; if ``slip`` is outside ``[0, 1]`` or ``pit`` is not a known mode; if a
        cell reward is on a wall or off the grid or is not a finite number; if ``max_steps``
        is not a positive integer or ``gamma`` is outside ``[0, 1]``.
    """

    def __init__(
        self,
        cells: Sequence[Sequence[Cell | str | int]] | np.ndarray,
        rewards: Rewards | None = None,
        slip: float = 0.0,
        pit: str = "terminal",
        name: str | None = None,
        cell_rewards: Mapping[tuple[int, int], float] | None = None,
        max_steps: int | None = None,
        gamma: float | None = None,
        gym_actions: Sequence[Action | int] | None = None,
    ) -> None:
        grid = _parse_grid(cells)
        rewards = Rewards() if rewards is None else rewards
        if not isinstance(rewards, Rewards):
            raise ValueError(f"rewards must be a qwidget.Rewards, got {rewards!r}")
        slip = checks.unit_interval("slip", slip)
        if pit not in PIT_MODES:
            raise ValueError(f"pit must be one of {', '.join(map(repr, PIT_MODES))}, got {pit!r}")
        if not (name is None or isinstance(name, str)):
            raise ValueError(f"name must be a string or None, got {name!r}")
        own_rewards = _check_cell_rewards(grid, cell_rewards)
        if max_steps is not None:
            max_steps = checks.positive_int("max_steps", max_steps)
        if gamma is not None:
            gamma = checks.unit_interval("gamma", gamma)
        if gym_actions is not None:
            gym_actions = _check_gym_actions(gym_actions)

        grid.setflags(write=False)
        rows, cols = grid.shape
        self._set(
            _grid=grid,
            rewards=rewards,
            slip=slip,
            pit=pit,
            name=name,
            cell_rewards=own_rewards,
            max_steps=max_steps,
            gamma=gamma,
            gym_actions=gym_actions,
            rows=rows,
            cols=cols,
            n_states=rows * cols,
            n_actions=len(Action),
            start=int(np.flatnonzero(grid.ravel() == Cell.START)[0]),
        )
        self._build_tables()

    # -- immutability -------------------------------------------------------------------------

    def _set(self, **attributes) -> None:
        """Set attributes while the world is being built (the only writes it ever takes)."""
        for attribute, value in attributes.items():
            object.__setattr__(self, attribute, value)

    def __setattr__(self, attribute: str, value: object) -> None:
        # The transition tables are derived from the rules once; a rule changed afterwards
        # would leave them describing another world. A changed world is a new one.
        if attribute in _RULES:
            how = f"world.replace({attribute}=...)"
        else:
            how = "world.replace(...) with a rule, or world.with_cell(x, y, kind) for a cell"
        raise AttributeError(
            f"a GridWorld cannot be changed (tried to set {attribute!r}): use {how}, "
            "which returns a new, checked world"
        )

    def __delattr__(self, attribute: str) -> None:
        raise AttributeError(f"a GridWorld cannot be changed (tried to delete {attribute!r})")

    def __reduce__(self):
        # Copied and pickled as its cells and rules, rebuilt (and checked) like a new world: the
        # tables are derived, and the read-only view of the cell rewards cannot be pickled.
        options = {rule: getattr(self, rule) for rule in _RULES}
        options["cell_rewards"] = dict(self.cell_rewards)
        options["gym_actions"] = self.gym_actions
        return (_rebuild, (self._grid.tolist(), options))

    # -- construction -------------------------------------------------------------------------

    @classmethod
    def from_gymnasium(cls, env) -> GridWorld:
        """The world of a Gymnasium FrozenLake or CliffWalking environment.

        Its map and rules are the environment's (probabilities taken from ``P``), checked
        against ``P`` before it is returned, and ``world.gym_actions`` keeps the
        environment's action order. See :func:`qwidget.engine.gymnasium_maps.world_from_gymnasium`.

        >>> import gymnasium                                      # doctest: +SKIP
        >>> world = GridWorld.from_gymnasium(gymnasium.make("FrozenLake-v1"))  # doctest: +SKIP
        >>> [a.name for a in world.gym_actions]                   # doctest: +SKIP
        ['LEFT', 'DOWN', 'RIGHT', 'UP']

        Raises
        ------
        ValueError
            If ``env`` is neither environment, or its model is one qwidget's rules cannot
            reproduce (the message names the first states that differ).
        """
        from .gymnasium_maps import model_differences, read_gymnasium

        read = read_gymnasium(env)
        if isinstance(read, GridWorld):  # qwidget's own environment
            return read
        world = cls.from_text(
            read.text,
            rewards=Rewards(**read.rewards),
            slip=read.slip,
            pit=read.pit,
            name=read.name,
            max_steps=read.max_steps,
            gym_actions=read.gym_actions,
        )
        differences = model_differences(world, read.P, read.gym_actions)
        if differences:
            raise ValueError(
                f"{read.name} has rules qwidget cannot reproduce; first differences: "
                + "; ".join(differences[:3])
            )
        return world

    @classmethod
    def from_text(cls, text: str, **options) -> GridWorld:
        """Build a world from a text map, one line per row.

        ``S`` start, ``.`` empty, ``#`` wall, ``X`` pit, ``G`` goal (Gymnasium's ``F`` and ``H``
        are read as empty and pit). Blank lines and surrounding spaces are ignored. Other keyword
        arguments go to :class:`GridWorld`.

        Examples
        --------
        Two exits, the near one worth less than the far one (the goal's reward is overridden
        for the cell (1, 0)):

        >>> world = GridWorld.from_text("SG.G", cell_rewards={(1, 0): 1.0})
        >>> world.cell_reward(1, 0), world.cell_reward(3, 0)
        (1.0, 100.0)

        Raises
        ------
        ValueError
            If the map is empty or ragged or holds an unknown character (see ``GridWorld``).
        """
        if not isinstance(text, str):
            raise ValueError(f"a text map must be a string, got {type(text).__name__}")
        lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
        if not lines:
            raise ValueError("the map is empty: give at least one row, e.g. 'S.G'")
        return cls([list(line) for line in lines], **options)

    def to_text(self) -> str:
        """The map as text, one line per row; ``GridWorld.from_text`` reads it back."""
        return "\n".join("".join(Cell(v).char for v in row) for row in self._grid)

    @classmethod
    def load_map(cls, path: str | os.PathLike) -> GridWorld:
        """The world in a map file: a text map under a short header of its rules.

        The format, with an example, is described at the top of :mod:`qwidget.engine.world`.

        Raises
        ------
        OSError
            If the file cannot be read.
        ValueError
            If it is not UTF-8 text or not a valid map file; the message names the file, the
            line and what is allowed there.
        """
        try:
            # utf-8-sig: Windows editors may start a UTF-8 file with a byte-order mark.
            text = Path(path).read_text(encoding="utf-8-sig")
        except UnicodeDecodeError:
            raise ValueError(f"{path} is not a qwidget map: it is not UTF-8 text") from None
        return cls.from_map_text(text, source=str(path))

    def save_map(self, path: str | os.PathLike) -> None:
        """Write this world to a map file that :meth:`load_map` reads back as an equal world.

        The file is written atomically (a failure leaves an existing file as it was).

        Raises
        ------
        ValueError
            If the name cannot be written on one line (see :meth:`to_map_text`); nothing is
            written then.
        OSError
            If the file cannot be written.
        """
        files.write_text(path, self.to_map_text())

    @classmethod
    def from_map_text(cls, text: str, source: str = "the map text") -> GridWorld:
        """The world the text of a map file describes (see :meth:`load_map`).

        Parameters
        ----------
        text : str
            The header and the map.
        source : str
            What to call the text in error messages (``load_map`` gives the file's path).

        Raises
        ------
        ValueError
            If a line is not a known setting, a value is not allowed, a setting is given twice,
            there is no ``map:`` line, or the map is not a valid grid; the message names the
            line.

        Examples
        --------
        >>> world = GridWorld.from_map_text("slip: 0.1\\nreward (1, 0): 5\\nmap:\\nS.G")
        >>> world.slip, world.cell_reward(1, 0)
        (0.1, 5.0)
        """
        return _read_map_file(text, source)

    def to_map_text(self) -> str:
        """This world as the text of a map file; :meth:`from_map_text` reads it back.

        Every rule is written out, and the name and the suggestions when the world has them,
        so the file says everything to a reader who does not know the defaults. Numbers are
        written in Python's shortest exact form (``0.6666666666666666`` for 2/3), so they read
        back exactly.

        Raises
        ------
        ValueError
            If the name cannot be written on one header line: it holds a line break, starts
            or ends with spaces, or is empty.
        """
        name = self.name
        if name is not None and (not name or name != name.strip() or len(name.splitlines()) != 1):
            raise ValueError(
                f"the world's name {name!r} cannot be saved in a map file: it must be one line "
                "without spaces at either end; world.replace(name=...) gives a copy with another"
            )
        out = ["# A qwidget map: settings, then the grid (see qwidget.engine.world)."]
        if name is not None:
            out.append(f"name: {name}")
        given = self.rewards.as_dict().items()
        out.append("rewards: " + " ".join(f"{key}={_number_text(v)}" for key, v in given))
        out += [f"reward ({x}, {y}): {_number_text(v)}" for (x, y), v in self.cell_rewards.items()]
        out += [f"slip: {_number_text(self.slip)}", f"pit: {self.pit}"]
        if self.max_steps is not None:
            out.append(f"max_steps: {self.max_steps}")
        if self.gamma is not None:
            out.append(f"gamma: {_number_text(self.gamma)}")
        out += ["map:", self.to_text()]
        return "\n".join(out) + "\n"

    def replace(self, **changes) -> GridWorld:
        """A new world with some of its rules (or its cells) changed, checked like a new one.

        Parameters
        ----------
        **changes
            Any of ``rewards``, ``slip``, ``pit``, ``name``, ``cell_rewards`` (the whole set of
            overrides), ``max_steps``, ``gamma`` and ``cells`` (a whole new grid). The cell
            rewards are kept unless given: a new grid must leave them on cells they can be on.

        Raises
        ------
        ValueError
            If a name is not one of those, or a value is not allowed (as for ``GridWorld``).

        Examples
        --------
        >>> icy = GridWorld.from_text("S.G").replace(slip=0.2)
        >>> icy.slip
        0.2
        """
        unknown = set(changes) - set(_RULES) - {"cells"}
        if unknown:
            allowed = ", ".join(sorted({*_RULES, "cells"}))
            raise ValueError(f"unknown rule {sorted(unknown)}; allowed: {allowed}")
        options = {rule: getattr(self, rule) for rule in _RULES}
        options["cell_rewards"] = dict(self.cell_rewards)
        options["gym_actions"] = self.gym_actions  # where the world came from stays with it
        cells = changes.pop("cells", self._grid)
        return GridWorld(cells, **(options | changes))

    def with_rules(self, **changes) -> GridWorld:
        """The first release's name of :meth:`replace` for rules; kept for existing code."""
        unknown = set(changes) - set(_RULES)
        if unknown:
            raise ValueError(
                f"unknown rule {sorted(unknown)}; allowed: {', '.join(sorted(_RULES))}"
            )
        return self.replace(**changes)

    def with_cell(self, x: int, y: int, cell: Cell | str) -> GridWorld:
        """A new world with the cell at ``(x, y)`` replaced; the rules are kept.

        These are the map-editing rules, in one place for the engine, the widget and the
        lessons; each refusal's message is written to be shown to a student as it is.

        A cell that changes kind loses its own reward, if it had one: the new cell pays what
        its kind pays (a +10 goal turned into a wall or an empty cell keeps nothing of the 10).

        Raises
        ------
        ValueError
            If ``(x, y)`` is off the grid or ``cell`` is no kind of cell; if the start would be
            replaced or a second start added (a map has exactly one); if the last goal would be
            removed (a map needs one).
        """
        cell = Cell.parse(cell)
        self._check_xy(x, y)
        current = Cell(int(self._grid[y, x]))
        if current == cell:
            return self
        if cell == Cell.START:
            raise ValueError("the start cannot be moved or added: a map has exactly one start")
        if current == Cell.START:
            raise ValueError(f"the start ({x}, {y}) cannot be changed: edit another cell")
        if current == Cell.GOAL and np.count_nonzero(self.goal) == 1:
            raise ValueError(f"({x}, {y}) is the only goal: add another goal before removing it")
        grid = self._grid.copy()
        grid[y, x] = cell
        kept = {at: reward for at, reward in self.cell_rewards.items() if at != (x, y)}
        return self.replace(cells=grid, cell_rewards=kept)

    def toggled(self, x: int, y: int, cell: Cell | str) -> GridWorld:
        """:meth:`with_cell`, but a cell that already is ``cell`` becomes empty (an edit tool).

        Raises
        ------
        ValueError
            As :meth:`with_cell`.
        """
        cell = Cell.parse(cell)
        self._check_xy(x, y)
        return self.with_cell(x, y, Cell.EMPTY if self.cell(x, y) == cell else cell)

    # -- reading ------------------------------------------------------------------------------

    @property
    def cells(self) -> np.ndarray:
        """The grid as a read-only ``(rows, cols)`` array of ``Cell`` values."""
        return self._grid

    def cell(self, x: int, y: int) -> Cell:
        """The kind of cell at ``(x, y)``."""
        self._check_xy(x, y)
        return Cell(int(self._grid[y, x]))

    def state_of(self, x: int, y: int) -> int:
        """The state index of the cell ``(x, y)``."""
        self._check_xy(x, y)
        return int(y) * self.cols + int(x)

    def position(self, state: int) -> tuple[int, int]:
        """The ``(x, y)`` of a state."""
        state = self._check_state(state)
        return state % self.cols, state // self.cols

    def cell_reward(self, x: int, y: int) -> float:
        """What moving into the cell ``(x, y)`` pays.

        The cell's own reward if ``cell_rewards`` has one, otherwise its kind's: ``step`` for
        an empty cell or the start, ``pit`` for a pit, ``goal`` for a goal. A wall is never
        entered; for a wall this is ``rewards.wall``, what trying to enter it pays.

        Raises
        ------
        ValueError
            If ``(x, y)`` is off the grid.
        """
        self._check_xy(x, y)
        own = self.cell_rewards.get((int(x), int(y)))
        if own is not None:
            return own
        return self._kind_reward(int(self._grid[y, x]))

    def _kind_reward(self, kind: int) -> float:
        """The reward ``rewards`` gives for entering a cell of ``kind`` (the bump, for a wall)."""
        if kind == _GOAL:
            return self.rewards.goal
        if kind == _PIT:
            return self.rewards.pit
        if kind == _WALL:
            return self.rewards.wall
        return self.rewards.step

    def is_terminal(self, state: int) -> bool:
        """Whether an episode ends on arriving in ``state`` (a goal, or a pit in terminal mode)."""
        return bool(self.terminal[self._check_state(state)])

    def is_open(self, state: int) -> bool:
        """Whether ``state`` is open: the agent can stand there, so it has Q values.

        ``world.open_states[state]``, checked; see :attr:`open_states`.
        """
        return bool(self.open_states[self._check_state(state)])

    def outcomes(self, state: int, action: int) -> list[tuple[float, int, float, bool]]:
        """The possible results of ``action`` in ``state``, like Gymnasium's ``P[s][a]``.

        Returns
        -------
        list of (probability, next_state, reward, terminated)
            Outcomes with positive probability; equal outcomes are merged, so the probabilities
            sum to 1. From a terminal, wall or pit state the only outcome is staying,
            reward 0.
        """
        state = self._check_state(state)
        action = self._check_action(action)
        merged: dict[tuple[int, float, bool], float] = {}
        for k in range(3):
            probability = float(self.probability[state, action, k])
            if probability > 0.0:
                key = (
                    int(self.next_state[state, action, k]),
                    float(self.reward[state, action, k]),
                    bool(self.done[state, action, k]),
                )
                merged[key] = merged.get(key, 0.0) + probability
        return [(p, s2, r, d) for (s2, r, d), p in merged.items()]

    def step(
        self, state: int, action: int, rng: np.random.Generator | None = None
    ) -> tuple[int, float, bool]:
        """Take ``action`` in ``state``.

        Parameters
        ----------
        state, action : int
            Where the agent is and what it does.
        rng : numpy.random.Generator, optional
            Draws the slip and the reward's noise. Needed only when ``slip > 0`` or
            ``rewards.noise > 0``.

        Returns
        -------
        (next_state, reward, terminated)
            The reward includes the noise, if the rules have any.
        """
        if rng is None and (self.slip > 0.0 or self.rewards.noise > 0.0):
            why = "slippery" if self.slip > 0.0 else "noisy (rewards.noise > 0)"
            raise ValueError(f"this world is {why}: pass rng=numpy.random.default_rng(...)")
        return self._step(self._check_state(state), self._check_action(action), rng)

    def _step(self, state: int, action: int, rng) -> tuple[int, float, bool]:
        """``step`` for a valid state and action."""
        next_state, reward, terminated = self.transitions[state][action][
            self._draw(state, action, rng)
        ]
        if self.rewards.noise > 0.0:
            reward = reward + self.rewards.noise * float(rng.standard_normal())
        return next_state, reward, terminated

    def _draw(self, state: int, action: int, rng) -> int:
        """Which outcome happens: 0 the intended move, 1 and 2 the two perpendicular slips."""
        if self.slip == 0.0:
            return 0
        # One uniform number picks the outcome: below the first edge the intended move, then
        # the two slips (the edges are the cumulative probabilities).
        roll = rng.random()
        first, second = self.slip_edges[state][action]
        return 0 if roll < first else 1 if roll < second else 2

    def expected_reward(self) -> np.ndarray:
        """``(n_states, 4)`` expected immediate reward of each state-action pair."""
        return np.einsum("sak,sak->sa", self.probability, self.reward)

    def __eq__(self, other: object) -> bool:
        # The name is a label, not a rule: an edited copy of a preset keeps it, and a world
        # equal in every cell and rule to a preset is that preset.
        if not isinstance(other, GridWorld):
            return NotImplemented
        # The suggestions (max_steps, gamma) are labels too; the cell rewards are rules.
        return (
            np.array_equal(self._grid, other._grid)
            and self.rewards == other.rewards
            and self.slip == other.slip
            and self.pit == other.pit
            and self.cell_rewards == other.cell_rewards
        )

    def __hash__(self) -> int:
        own = tuple(self.cell_rewards.items())  # in state order, so equal worlds hash alike
        return hash((self.to_text(), self.rewards, self.slip, self.pit, own))

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return f"<GridWorld{label} {self.cols}x{self.rows} slip={self.slip:g} pit={self.pit!r}>"

    def __str__(self) -> str:
        return self.to_text()

    # -- the transition table -----------------------------------------------------------------

    def _build_tables(self) -> None:
        """Fill ``next_state``, ``reward``, ``done`` and ``probability``, shape (S, 4, 3).

        Outcome ``k = 0`` is the intended move, ``k = 1, 2`` the two perpendicular slips.
        """
        flat = self._grid.ravel()
        wall, goal, pits = flat == Cell.WALL, flat == Cell.GOAL, flat == Cell.PIT
        # What entering each cell pays: its kind's reward, or its own. A restart pit's reward
        # is paid on the way in, before the agent is sent back (not the start's).
        entering = [self._kind_reward(kind) for kind in flat.tolist()]
        for (x, y), reward in self.cell_rewards.items():
            entering[y * self.cols + x] = reward
        terminal = goal | (pits if self.pit == "terminal" else False)
        # A pit in "restart" mode sends the agent back to the start, so it never stands there
        # either: like walls and terminal cells it is closed, and its Q row stays 0.
        open_states = ~(terminal | wall | pits)
        for mask in (wall, goal, pits, terminal, open_states):
            mask.setflags(write=False)
        self._set(wall=wall, goal=goal, pits=pits, terminal=terminal, open_states=open_states)

        # The outcomes are worked out with plain Python values first: ``transitions[s][a][k]``
        # is ``(next_state, reward, terminated)``. The code that reads one entry at a time
        # (``step``, the simulation's loops) keeps these lists, several times cheaper to index
        # than numpy arrays; the numpy tables are made from them in one go. The grid is read as
        # plain ints too: comparing numpy scalars with Enum members made building a world slow.
        kinds = self._grid.tolist()
        transitions = []
        for state in range(self.n_states):
            if not open_states[state]:
                # Nothing happens from here: the agent is never asked to act in these states.
                transitions.append((((state, 0.0, True),) * 3,) * self.n_actions)
                continue
            transitions.append(
                tuple(
                    tuple(
                        self._move(state, direction, kinds, entering)
                        for direction in (action, *action.perpendicular)
                    )
                    for action in Action
                )
            )
        table = np.array(transitions, dtype=np.float64)  # (S, 4, 3, 3): state, reward, flag
        single = np.array([1.0, 0.0, 0.0])
        split = np.array([1.0 - self.slip, self.slip / 2, self.slip / 2])
        probability = np.where(open_states[:, None, None], split, single).repeat(
            self.n_actions, axis=1
        )
        cumulative = np.cumsum(probability, axis=2)
        tables = {
            "next_state": table[..., 0].astype(np.intp),
            "reward": table[..., 1].copy(),
            "done": table[..., 2].astype(bool),
            "probability": probability,
            "cumulative": cumulative,
        }
        for array in tables.values():
            array.setflags(write=False)
        # The chance of each outcome k of a move from an open cell, as plain floats.
        self._set(outcome_chances=(1.0 - self.slip, self.slip / 2, self.slip / 2))
        # Tuples, not lists: the loops index them as cheaply, and nobody can change them.
        edges = tuple(tuple(tuple(pair) for pair in row) for row in cumulative[:, :, :2].tolist())
        # ``positions[s]``: the ``(x, y)`` of state ``s``, looked up where every step needs one.
        cols = self.cols
        positions = tuple((state % cols, state // cols) for state in range(self.n_states))
        self._set(transitions=tuple(transitions), slip_edges=edges, positions=positions, **tables)

    def _move(
        self, state: int, direction: Action, kinds: list[list[int]], entering: list[float]
    ) -> tuple[int, float, bool]:
        """Where a move in ``direction`` from ``state`` ends.

        ``kinds`` is the grid as lists, ``entering[s]`` what moving into state ``s`` pays.
        """
        x, y = state % self.cols, state // self.cols
        dx, dy = MOVES[direction]
        nx, ny = x + dx, y + dy
        if not (0 <= nx < self.cols and 0 <= ny < self.rows) or kinds[ny][nx] == _WALL:
            return state, self.rewards.wall, False
        target = ny * self.cols + nx
        kind = kinds[ny][nx]
        if kind == _GOAL:
            return target, entering[target], True
        if kind == _PIT:
            if self.pit == "restart":
                return self.start, entering[target], False
            return target, entering[target], True
        return target, entering[target], False

    # -- validation ---------------------------------------------------------------------------

    def _check_xy(self, x: int, y: int) -> None:
        _check_position(x, y, self.rows, self.cols)

    def _check_state(self, state: int) -> int:
        return checks.index("state", state, self.n_states)

    def _check_action(self, action: int) -> int:
        if type(action) is int and 0 <= action < self.n_actions:
            return action
        if not (checks.is_int(action) and 0 <= action < self.n_actions):
            names = ", ".join(f"{a.value} ({a.name})" for a in Action)
            raise ValueError(f"action must be one of {names}, got {action!r}")
        return int(action)


def _check_gym_actions(gym_actions: object) -> tuple[Action, ...]:
    """``gym_actions`` as a tuple of the four actions, each once, in the environment's order."""
    try:
        order = tuple(Action(int(a)) for a in gym_actions)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        order = ()
    if sorted(order) != list(Action):
        raise ValueError(
            "gym_actions must list each of Action.UP, DOWN, LEFT, RIGHT once, in the "
            f"environment's order, got {gym_actions!r}"
        )
    return order


def _rebuild(cells: list[list[int]], options: dict) -> GridWorld:
    """A world from its cells and rules (how copies and pickles are made)."""
    return GridWorld(cells, **options)


def _check_position(x: object, y: object, rows: int, cols: int, what: str = "position") -> None:
    """That ``(x, y)`` are whole numbers naming a cell of a ``rows × cols`` grid."""
    if not (checks.is_int(x) and checks.is_int(y) and 0 <= x < cols and 0 <= y < rows):
        raise ValueError(
            f"{what} ({x!r}, {y!r}) is off the grid; x must be in 0..{cols - 1} "
            f"and y in 0..{rows - 1}"
        )


def check_cell_reward(
    grid: np.ndarray, at: object, reward: object
) -> tuple[tuple[int, int], float]:
    """One entry of ``cell_rewards`` checked against ``grid``: ``((x, y), reward)``.

    Map files check their reward lines one at a time with it, to name the line at fault.

    Raises
    ------
    ValueError
        If ``at`` is not an ``(x, y)`` pair of whole numbers on the grid, the cell is a wall,
        or ``reward`` is not a finite number within the reward limit.
    """
    if isinstance(at, str) or not (isinstance(at, Sequence) and len(at) == 2):
        raise ValueError(
            f"cell_rewards keys must be (x, y) pairs of whole numbers, got {at!r}; "
            "e.g. cell_rewards={(2, 0): 10.0}"
        )
    x, y = at
    rows, cols = grid.shape
    _check_position(x, y, rows, cols, what="the cell reward at")
    x, y = int(x), int(y)
    if grid[y, x] == _WALL:
        raise ValueError(
            f"the cell reward at ({x}, {y}) is on a wall, and a wall is never entered (bumping "
            "into it pays rewards.wall); a cell reward can go on an empty cell, the start, a pit "
            "or a goal"
        )
    return (x, y), _reward(f"the cell reward at ({x}, {y})", reward)


def _check_cell_rewards(grid: np.ndarray, cell_rewards: object) -> Mapping[tuple[int, int], float]:
    """``cell_rewards`` checked, as a read-only mapping in state order (rows from the top)."""
    if cell_rewards is None:
        cell_rewards = {}
    if not isinstance(cell_rewards, Mapping):
        raise ValueError(
            f"cell_rewards must be a dict of (x, y) to a reward, e.g. {{(2, 0): 10.0}}, "
            f"got {cell_rewards!r}"
        )
    checked = dict(check_cell_reward(grid, at, reward) for at, reward in cell_rewards.items())
    ordered = dict(sorted(checked.items(), key=lambda item: (item[0][1], item[0][0])))
    return MappingProxyType(ordered)


def _parse_grid(cells: Iterable[Iterable[Cell | str | int]] | np.ndarray) -> np.ndarray:
    if isinstance(cells, str):
        raise ValueError("pass a text map to GridWorld.from_text, not to GridWorld(...)")
    try:
        rows = [list(row) for row in cells]
    except TypeError:
        raise ValueError(f"cells must be a sequence of rows, got {cells!r}") from None
    if not rows or not rows[0]:
        raise ValueError("the map is empty: give at least one row with at least one cell")
    widths = {len(row) for row in rows}
    if len(widths) > 1:
        lengths = ", ".join(str(len(row)) for row in rows)
        raise ValueError(f"the map is ragged: every row must have the same length, got {lengths}")
    grid = np.empty((len(rows), len(rows[0])), dtype=np.int8)
    for y, row in enumerate(rows):
        for x, value in enumerate(row):
            try:
                grid[y, x] = Cell.parse(value)
            except ValueError:
                raise ValueError(
                    f"unknown map character {value!r} at ({x}, {y}); allowed: {MAP_CHARACTERS}"
                ) from None
    starts = int(np.count_nonzero(grid == Cell.START))
    if starts != 1:
        found = "no start" if starts == 0 else f"{starts} starts"
        raise ValueError(f"the map must have exactly one start (S), found {found}")
    if not np.any(grid == Cell.GOAL):
        raise ValueError("the map must have at least one goal (G), found none")
    return grid


# -- map files ------------------------------------------------------------------------------

#: The settings a map file's header may hold (an unknown one's error lists them).
MAP_SETTINGS = ("name", "rewards", "reward (x, y)", "slip", "pit", "max_steps", "gamma")

_CELL_REWARD = re.compile(r"reward\s*\((?P<x>[^,()]*),(?P<y>[^,()]*)\)")
_WHOLE = re.compile(r"[+-]?\d+")
_FRACTION = re.compile(r"(?P<top>[^/]+)/(?P<bottom>[^/]+)")


def _read_map_file(text: str, source: str) -> GridWorld:
    """``GridWorld.from_map_text``: the header, then the grid, then the cells' own rewards."""
    if not isinstance(text, str):
        raise ValueError(f"a map file's text must be a string, got {type(text).__name__}")
    lines = text.splitlines()
    options, reward_lines, map_line = _read_header(lines, source)
    world = _read_grid(lines, map_line, source, options)
    rewards = {}
    for number, at, value in reward_lines:
        try:
            # Checked one at a time against the grid, so the message names the line.
            rewards[at] = check_cell_reward(
                world.cells, at, _number(value, f"the cell reward at {at}")
            )[1]
        except ValueError as error:
            raise ValueError(f"{source}, line {number}: {error}") from None
    return world.replace(cell_rewards=rewards) if rewards else world


def _read_header(lines: list[str], source: str) -> tuple[dict, list, int]:
    """The settings before ``map:`` (checked), the cell reward lines, and the ``map:`` line."""
    options: dict[str, object] = {}
    seen: dict[object, int] = {}
    reward_lines: list[tuple[int, tuple[int, int], str]] = []
    map_line = None
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        where = f"{source}, line {number}"
        key, colon, value = line.partition(":")
        key, value = " ".join(key.split()).lower(), value.strip()
        if not colon:
            raise ValueError(
                f"{where}: expected 'setting: value' or 'map:', got {line!r}; the settings are "
                f"{', '.join(MAP_SETTINGS)}, and the grid comes after a line 'map:'"
            )
        if key == "map":
            if value:
                raise ValueError(
                    f"{where}: the grid starts on the line after 'map:'; put nothing after "
                    f"'map:' on its own line, got {value!r}"
                )
            map_line = number
            break
        cell = _CELL_REWARD.fullmatch(key)
        name = "reward (x, y)" if cell else key
        if name not in MAP_SETTINGS:
            raise ValueError(
                f"{where}: unknown setting {key!r}; allowed: {', '.join(MAP_SETTINGS)}"
            )
        seen_as: object = key
        if cell:
            parts = (cell["x"].strip(), cell["y"].strip())
            if not all(_WHOLE.fullmatch(part) for part in parts):
                raise ValueError(
                    f"{where}: a cell's reward is written 'reward (x, y): value' with whole "
                    f"numbers x and y (the column and the row, from 0), got {key!r}"
                )
            seen_as = (int(parts[0]), int(parts[1]))
        if seen_as in seen:
            again = f"the reward of cell {seen_as}" if cell else key
            raise ValueError(f"{where}: {again} is given twice (first on line {seen[seen_as]})")
        seen[seen_as] = number
        if cell:
            reward_lines.append((number, seen_as, value))
            continue
        try:
            options[key] = _setting(key, value)
            # The world's own checks, so a file gets the words GridWorld(...) would give.
            GridWorld.from_text("SG", **{key: options[key]})
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None
    if map_line is None:
        raise ValueError(
            f"{source}: no 'map:' line; a map file is a header of 'setting: value' lines, then a "
            "line 'map:' and the grid, one row per line"
        )
    return options, reward_lines, map_line


def _setting(key: str, value: str) -> object:
    """A header value read as the type its setting takes (the world checks the range)."""
    if key == "name":
        if not value:
            raise ValueError("name is empty: write the name after 'name:', or leave the line out")
        return value
    if key == "pit":
        return value
    if key == "max_steps":
        return int(value) if _WHOLE.fullmatch(value) else value
    if key == "rewards":
        return _rewards(value)
    return _number(value, key)  # slip, gamma


def _rewards(value: str) -> Rewards:
    allowed = [field.name for field in fields(Rewards)]
    given: dict[str, object] = {}
    # The example shows the four rewards (a map seldom needs ``noise=``, which is allowed too).
    example = " ".join(f"{name}={value:g}" for name, value in Rewards().as_dict().items())
    for pair in value.replace(",", " ").split():
        name, equals, number = pair.partition("=")
        if not (equals and name and number):
            raise ValueError(
                f"write the rewards as name=value pairs, e.g. 'rewards: {example}'; got {pair!r}"
            )
        if name not in allowed:
            raise ValueError(f"unknown reward {name!r}; allowed: {', '.join(allowed)}")
        if name in given:
            raise ValueError(f"the reward {name} is given twice")
        given[name] = _number(number, name)
    if not given:
        raise ValueError(f"no rewards after 'rewards:'; e.g. 'rewards: {example}'")
    return Rewards(**given)


def _number(text: str, name: str) -> float | str:
    """``text`` as a float if it is a decimal or a fraction; the text itself if not.

    Text is handed on unchanged so the world's check refuses it with its own words
    (``slip must be a number, got 'abc'``).
    """
    try:
        return float(text)
    except ValueError:
        pass
    fraction = _FRACTION.fullmatch(text)
    if fraction:
        try:
            top, bottom = float(fraction["top"]), float(fraction["bottom"])
        except ValueError:
            return text
        if bottom == 0.0:
            raise ValueError(f"{name} is {text}, which divides by zero") from None
        return top / bottom
    return text


def _read_grid(lines: list[str], map_line: int, source: str, options: dict) -> GridWorld:
    """The grid after the ``map:`` line, checked row by row so that errors name the line."""
    rows: list[tuple[int, str]] = [
        (number, line.strip())
        for number, line in enumerate(lines[map_line:], start=map_line + 1)
        if line.strip()
    ]
    if not rows:
        raise ValueError(
            f"{source}: the map after 'map:' (line {map_line}) is empty; give at least one row, "
            "e.g. 'S.G'"
        )
    width = len(rows[0][1])
    for y, (number, row) in enumerate(rows):
        for x, char in enumerate(row):
            if char not in _FROM_CHAR:
                raise ValueError(
                    f"{source}, line {number}: unknown map character {char!r} at ({x}, {y}); "
                    f"allowed: {MAP_CHARACTERS}"
                )
        if len(row) != width:
            raise ValueError(
                f"{source}, line {number}: this row has {len(row)} cells but the first row "
                f"(line {rows[0][0]}) has {width}; every row must have the same length"
            )
    try:
        return GridWorld.from_text("\n".join(row for _, row in rows), **options)
    except ValueError as error:  # the start and goal rules, which no single line breaks
        first, last = rows[0][0], rows[-1][0]
        where = f"line {first}" if first == last else f"lines {first}-{last}"
        raise ValueError(f"{source}, {where} (the map): {error}") from None


def _number_text(value: float) -> str:
    """A float in its shortest exact form, without a trailing ``.0`` (``-100``, ``0.2``)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text
