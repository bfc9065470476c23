"""Fit the widget into the room the page gives it: a 13-inch laptop, a projector, a zoom.

The browser reports the width of the output area the widget sits in and the window's height
(:class:`~qwidget.widget.reach.Reach` measures them); :func:`arrangement` turns them into a
plan, and :func:`apply` carries it out on the widget's parts:

- the panels stay beside the grid as long as the grid can keep at least ``SMALLEST_GRID``
  pixels there; the grid shrinks (a smaller cell size) to make room, never grows past its
  default;
- with less room the panels go below the grid, and nothing is wider than the room;
- on a short window the grid is also kept to the height left under the controls, and the
  Q-update panel comes first, above the action choice and the statistics, so Run, the grid
  and the arithmetic of the step fit on one screen;
- on a narrow room the edit tools take the width of their labels, so the controls wrap into
  fewer rows;
- on a short window or a narrow room the controls are compact (the ``qw-compact`` class,
  rules in widget.css): their rows flow into one another, so a row holds as many controls as
  fit instead of breaking where a group ends, in slightly lower rows and shorter sliders.
  At 1366 × 768 this brings Back and the timeline up under the grid, at 1024 × 768 the whole
  grid under the controls.

:func:`arrangement` is pure, so the plan can be tested without a browser.
"""

from __future__ import annotations

from dataclasses import dataclass

from .layout import GRID_TARGET, RIGHT_WIDTH

__all__ = ["Arrangement", "arrangement", "apply", "COMPACT_CLASS"]

#: The widget's padding on each side and the gap between grid and panels (widget.css, layout).
PADDING, GAP = 14, 14
#: Slack for borders and rounding: a row one pixel too wide wraps.
SLACK = 8
#: The smallest grid that keeps the panels beside it.
SMALLEST_GRID = 300
#: Below this window height the Q-update panel moves up (a laptop is 768 pixels high).
SHORT_WINDOW = 900
#: Below this room the edit tools shrink to their labels (one row of controls less).
NARROW = 1000
#: On a short window, the height the controls above the grid and the page's own bars take:
#: the grid gets the rest, so Run, the whole grid and the panels fit on one screen.
ABOVE_GRID = 400
#: The same when the panels go below the grid (a narrow room): the compact controls take more
#: rows there (measured at 1024 × 768: 360 pixels from the notebook's top to the grid).
ABOVE_STACKED_GRID = 460
#: The smallest grid a short window shrinks it to.
SHORTEST_GRID = 240


@dataclass(frozen=True)
class Arrangement:
    """Where things go.

    Attributes
    ----------
    grid_target : int
        The grid's width in pixels (its cells are sized to it).
    beside : bool
        The panels are beside the grid (False: below it).
    panel_width : int
        The panels' column width.
    update_first : bool
        The Q-update panel comes first, before the action choice and the statistics.
    narrow : bool
        The edit tools are as wide as their labels.
    compact : bool
        The controls are compact (short window or narrow room).
    """

    grid_target: int = GRID_TARGET
    beside: bool = True
    panel_width: int = RIGHT_WIDTH
    update_first: bool = False
    narrow: bool = False
    compact: bool = False


#: The CSS class of compact controls (widget.css).
COMPACT_CLASS = "qw-compact"


def arrangement(width: int, height: int = 0) -> Arrangement:
    """The plan for an output area ``width`` pixels wide in a window ``height`` pixels high.

    Parameters
    ----------
    width, height : int
        As the browser measured them; 0 means not known yet (the default plan).

    Returns
    -------
    Arrangement
    """
    if width <= 0:
        return Arrangement()
    inner = width - 2 * PADDING - SLACK
    short = 0 < height < SHORT_WINDOW
    narrow = width < NARROW
    beside_room = inner - GAP - RIGHT_WIDTH
    tall = max(SHORTEST_GRID, height - ABOVE_GRID) if short else GRID_TARGET
    if beside_room >= SMALLEST_GRID:
        grid = min(GRID_TARGET, beside_room, tall)
        return Arrangement(
            grid, True, RIGHT_WIDTH, short or grid < GRID_TARGET, narrow, short or narrow
        )
    room = max(inner, 200)
    if short:
        tall = max(SHORTEST_GRID, height - ABOVE_STACKED_GRID)
    return Arrangement(
        min(GRID_TARGET, room, tall), False, min(RIGHT_WIDTH, room), short, narrow, short or narrow
    )


def apply(plan: Arrangement, painter, panels, tools, root=None) -> bool:
    """Lay the widget's parts out by ``plan``; True if the grid's size changed (repaint all).

    ``painter`` is the ``GridPainter``, ``panels`` the layout's ``Panels``, ``tools`` the
    edit tools' buttons, ``root`` the widget's outer box (it gets ``COMPACT_CLASS``).
    """
    if root is not None:
        compact = COMPACT_CLASS in root._dom_classes
        if plan.compact and not compact:
            root.add_class(COMPACT_CLASS)
        elif compact and not plan.compact:
            root.remove_class(COMPACT_CLASS)
    resized = painter.set_target(plan.grid_target)
    panels.least = plan.grid_target + 1
    right, main = panels.right, panels.main
    width = f"{plan.panel_width}px"
    if right.layout.width != width:
        right.layout.width = right.layout.min_width = width
    flow = "row wrap" if plan.beside else "column"
    if main.layout.flex_flow != flow:
        main.layout.flex_flow = flow
    cards = [panels.stats, panels.choice, panels.update]
    order = [panels.update, panels.choice, panels.stats] if plan.update_first else cards
    rest = [child for child in right.children if child not in cards]
    wanted = (*order, *rest)
    if tuple(right.children) != wanted:
        right.children = wanted
    for button in tools:
        # The reward tool's word is the longest: it keeps its own width (controls.py).
        wide = "112px" if "qw-tool-reward" in button._dom_classes else "84px"
        tool_width = "auto" if plan.narrow else wide
        if button.layout.width != tool_width:
            button.layout.width = tool_width
    return resized
