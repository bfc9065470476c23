"""The Q table as a table people (and screen readers) can read, without pandas.

:func:`q_table` turns a world and a Q array into a :class:`QTable`: one row per open state,
as ``(x, y)``, with its four Q values and its best action(s). A notebook shows it as a real
HTML ``<table>`` (caption, header cells with ``scope``), ``print`` as aligned text.
"""

from __future__ import annotations

from dataclasses import dataclass
from html import escape

import numpy as np

from ..engine.world import Action, GridWorld

__all__ = ["QTable", "q_table"]

#: Values closer than this count as a tie for the best action (as rounding shows them).
TIE = 1e-9
MINUS = "\u2212"


@dataclass(frozen=True)
class QTable:
    """Q values by state, ready to read.

    Attributes
    ----------
    caption : str
        What the table shows (said first by a screen reader).
    positions : tuple of (int, int)
        Each row's state as ``(x, y)``.
    values : numpy.ndarray
        ``(rows, 4)`` Q values in action order (UP, DOWN, LEFT, RIGHT).
    best : tuple of tuple of str
        Each row's best action names (more than one is a tie).
    digits : int
        Decimals shown.
    """

    caption: str
    positions: tuple[tuple[int, int], ...]
    values: np.ndarray
    best: tuple[tuple[str, ...], ...]
    digits: int = 2

    #: The column headers after the state's.
    COLUMNS = tuple(f"Q {action.arrow} {action.name}" for action in Action)

    def __len__(self) -> int:
        return len(self.positions)

    def _number(self, value: float) -> str:
        return f"{value:.{self.digits}f}"

    def rows(self) -> list[tuple[str, ...]]:
        """Each row as strings: the state, the four values, the best action(s)."""
        return [
            (f"({x}, {y})", *(self._number(v) for v in row), " ".join(best))
            for (x, y), row, best in zip(self.positions, self.values, self.best, strict=True)
        ]

    def __str__(self) -> str:
        header = ("State (x, y)", *self.COLUMNS, "Best")
        lines = [header, *self.rows()]
        widths = [max(len(line[i]) for line in lines) for i in range(len(header))]

        def line(cells: tuple[str, ...]) -> str:
            state, *numbers, best = cells
            middle = [cell.rjust(width) for cell, width in zip(numbers, widths[1:-1], strict=True)]
            return "  ".join([state.ljust(widths[0]), *middle, best]).rstrip()

        rule = "  ".join("-" * width for width in widths)
        return "\n".join([self.caption, line(header), rule, *map(line, lines[1:])])

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        head = "".join(
            f'<th scope="col">{escape(name)}</th>' for name in ("State (x, y)", *self.COLUMNS)
        )
        body = []
        for cells, best in zip(self.rows(), self.best, strict=True):
            state, *numbers, _ = cells
            tds = "".join(
                f'<td style="text-align:right">{n.replace("-", MINUS)}</td>' for n in numbers
            )
            best_cell = f"<td>{escape(', '.join(best))}</td>"
            body.append(f'<tr><th scope="row">{escape(state)}</th>{tds}{best_cell}</tr>')
        return (
            '<table class="qw-q-table" style="font-variant-numeric:tabular-nums">'
            f"<caption>{escape(self.caption)}</caption>"
            f'<thead><tr>{head}<th scope="col">Best</th></tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table>"
        )


def q_table(world: GridWorld, q: np.ndarray, caption: str | None = None, digits: int = 2) -> QTable:
    """The Q values of ``world``'s open states (those with values), one row each.

    Parameters
    ----------
    world : GridWorld
    q : array_like of shape (world.n_states, 4)
    caption : str, optional
        Defaults to "Q table: N open states × 4 actions".
    digits : int
        Decimals shown, 0 to 10.

    Raises
    ------
    ValueError
        If ``q`` has the wrong shape or ``digits`` is out of range.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (world.n_states, len(Action)):
        raise ValueError(f"q must have shape ({world.n_states}, 4) for this world, got {q.shape}")
    if isinstance(digits, bool) or not isinstance(digits, int) or not 0 <= digits <= 10:
        raise ValueError(f"digits must be an integer from 0 to 10, got {digits!r}")
    states = np.flatnonzero(world.open_states)
    values = q[states]
    best = tuple(
        tuple(Action(a).name for a in np.flatnonzero(row >= row.max() - TIE)) for row in values
    )
    caption = caption or f"Q table: {len(states)} open states × 4 actions"
    return QTable(
        caption=caption,
        positions=tuple(world.position(int(s)) for s in states),
        values=values.copy(),
        best=best,
        digits=digits,
    )
