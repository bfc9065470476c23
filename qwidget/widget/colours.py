"""Every colour the widget paints, as data: two palettes (the sign of a value) in two themes.

``w.palette`` chooses how the sign of a Q value is coloured, ``w.theme`` the card the grid
sits on; a :class:`Look` is one of each, and :func:`look` gives it. :mod:`~qwidget.widget.scene`
(the picture's arrays), :mod:`~qwidget.widget.canvas` (lines, numbers, the curve) and the
legend of :mod:`~qwidget.widget.panels` take their colours from a look and nowhere else, so a
palette or theme switch reaches all of them; the widget's CSS classes ``qw-light`` and
``qw-colorblind`` (:func:`css_classes`, rules in :data:`CSS`) do the same for the HTML.

``"default"``
    Cyan and magenta triangles on a green and red heatmap: the first release's picture.
    Under deuteranopia green and red become two browns of nearly the same lightness.
``"colorblind"``
    Blue against orange, after Okabe & Ito's *Color Universal Design* (2008): the blue–orange
    axis is the one that protanopes and deuteranopes keep (they lose red–green), and for
    tritanopes (who lose blue–yellow) blue turns teal and orange turns pink-red, still far
    apart. ``tests/widget/test_colours.py`` checks this with the Machado et al. (2009)
    simulation on the colours the scene paints.

In every palette the sign is also drawn, not only coloured: a negative triangle carries a
small bar (a minus sign), so a printout in grey, or an eye that sees no hue, still reads it.

``"dark"`` is the first release's card. ``"light"`` is a light card for projectors (which
wash out dark colours) and light JupyterLab themes: light cells, darker hues, dark text.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass

from ..engine.world import Cell

__all__ = [
    "PALETTES",
    "THEMES",
    "Signs",
    "Theme",
    "Look",
    "look",
    "DEFAULT",
    "css_classes",
    "relative_luminance",
    "contrast_ratio",
    "CSS",
]

RGB = tuple[int, int, int]

#: The palettes (``w.palette``) and themes (``w.theme``), in the order messages list them.
PALETTES = ("default", "colorblind")
THEMES = ("dark", "light")


@dataclass(frozen=True)
class Signs:
    """How one palette colours the sign of a value in one theme.

    ``triangle_*`` are the hues the triangles reach at full magnitude (mixed from the theme's
    ``triangle_base``), ``heat_*`` those of the cell backgrounds (mixed from the cell's own
    colour), ``text_*`` the same hues as legible text on the theme's card (the legend's words
    and the panels' positive and negative numbers), and ``names`` how the legend names the
    triangle hues.
    """

    triangle_positive: RGB
    triangle_negative: RGB
    heat_positive: RGB
    heat_negative: RGB
    text_positive: RGB
    text_negative: RGB
    names: tuple[str, str]
    heat_names: tuple[str, str]


@dataclass(frozen=True, eq=False)
class Theme:
    """The colours of one card: cells, lines, marks, painted text, the curve and the HTML.

    ``dark_mark`` and ``light_mark`` are the minus bars on negative triangles: the dark one
    on light triangles, the light one on dark triangles, so the bar shows on any shade.
    ``error_stops`` and ``visits_stops`` are the sequential scales of the error and visits
    views, from "nothing" (the triangle base) to "much".
    """

    name: str
    cells: Mapping[Cell, RGB]
    grid_line: RGB
    triangle_base: RGB
    dark_mark: RGB
    light_mark: RGB
    number: RGB
    number_halo: RGB
    trail: RGB
    policy: RGB
    dp_policy: RGB
    slip: RGB
    outline: RGB
    hover: RGB
    undefined: RGB
    undefined_triangle: RGB
    undefined_hatch: RGB
    agent: RGB
    agent_face: RGB
    agent_eyes: RGB
    start_mark: RGB
    goal_mark: RGB
    goal_line: RGB
    pit_mark: RGB
    wall_mortar: RGB
    background: RGB
    card: RGB
    text: RGB
    muted: RGB
    curve_background: RGB
    curve_frame: RGB
    curve_zero: RGB
    curve_text: RGB
    curve_mean: RGB
    error_stops: tuple[tuple[float, RGB], ...]
    visits_stops: tuple[tuple[float, RGB], ...]


_DARK = Theme(
    name="dark",
    cells={
        Cell.EMPTY: (38, 44, 58),
        Cell.START: (40, 70, 120),
        Cell.WALL: (120, 104, 92),
        Cell.PIT: (14, 14, 18),
        Cell.GOAL: (222, 178, 44),
    },
    grid_line=(18, 20, 27),
    triangle_base=(24, 28, 38),
    dark_mark=(12, 14, 20),
    light_mark=(236, 238, 244),
    number=(255, 255, 255),
    number_halo=(0, 0, 0),
    trail=(255, 214, 102),
    policy=(255, 255, 255),
    dp_policy=(255, 190, 40),
    slip=(120, 210, 255),
    outline=(0, 229, 255),
    hover=(255, 255, 255),
    undefined=(92, 92, 100),
    undefined_triangle=(150, 150, 160),
    undefined_hatch=(62, 62, 70),
    agent=(244, 246, 251),
    agent_face=(52, 64, 96),
    agent_eyes=(120, 230, 255),
    start_mark=(236, 240, 250),
    goal_mark=(255, 252, 236),
    goal_line=(110, 76, 0),
    pit_mark=(226, 228, 236),
    wall_mortar=(86, 72, 62),
    background=(21, 24, 33),
    card=(28, 33, 48),
    text=(232, 234, 240),
    muted=(154, 163, 184),
    curve_background=(18, 21, 29),
    curve_frame=(44, 51, 72),
    curve_zero=(58, 66, 89),
    curve_text=(154, 163, 184),
    curve_mean=(255, 214, 102),
    error_stops=(
        (0.00, (24, 28, 38)),
        (0.25, (86, 36, 110)),
        (0.55, (196, 58, 74)),
        (0.80, (246, 140, 40)),
        (1.00, (255, 236, 120)),
    ),
    visits_stops=(
        (0.00, (24, 28, 38)),
        (0.30, (36, 64, 140)),
        (0.65, (50, 150, 215)),
        (1.00, (214, 240, 255)),
    ),
)

_LIGHT = Theme(
    name="light",
    cells={
        Cell.EMPTY: (226, 230, 238),
        Cell.START: (196, 214, 242),
        Cell.WALL: (120, 104, 92),
        Cell.PIT: (44, 44, 52),
        Cell.GOAL: (222, 178, 44),
    },
    grid_line=(170, 176, 190),
    triangle_base=(238, 241, 246),
    dark_mark=(16, 20, 28),
    light_mark=(255, 255, 255),
    number=(16, 20, 28),
    number_halo=(255, 255, 255),
    trail=(200, 120, 0),
    policy=(16, 20, 28),
    dp_policy=(150, 80, 0),
    slip=(0, 100, 180),
    outline=(0, 90, 160),
    hover=(16, 20, 28),
    undefined=(196, 196, 204),
    undefined_triangle=(150, 150, 160),
    undefined_hatch=(170, 170, 180),
    agent=(255, 255, 255),
    agent_face=(52, 64, 96),
    agent_eyes=(120, 230, 255),
    start_mark=(30, 60, 120),
    goal_mark=(255, 252, 236),
    goal_line=(110, 76, 0),
    pit_mark=(226, 228, 236),
    wall_mortar=(86, 72, 62),
    background=(244, 246, 250),
    card=(255, 255, 255),
    text=(27, 32, 48),
    muted=(80, 90, 110),
    curve_background=(255, 255, 255),
    curve_frame=(190, 196, 210),
    curve_zero=(170, 176, 190),
    curve_text=(80, 90, 110),
    curve_mean=(140, 78, 0),
    error_stops=(
        (0.00, (238, 241, 246)),
        (0.25, (250, 200, 120)),
        (0.55, (230, 100, 60)),
        (0.80, (170, 30, 90)),
        (1.00, (70, 10, 90)),
    ),
    visits_stops=(
        (0.00, (238, 241, 246)),
        (0.30, (170, 205, 235)),
        (0.65, (60, 130, 200)),
        (1.00, (10, 50, 120)),
    ),
)

_THEMES = {"dark": _DARK, "light": _LIGHT}

_SIGNS = {
    ("default", "dark"): Signs(
        triangle_positive=(0, 229, 255),
        triangle_negative=(255, 56, 200),
        heat_positive=(40, 170, 70),
        heat_negative=(210, 50, 50),
        text_positive=(0, 229, 255),
        text_negative=(255, 110, 214),  # lighter than the triangles': legible on every tile
        names=("cyan", "magenta"),
        heat_names=("green", "red"),
    ),
    ("default", "light"): Signs(
        triangle_positive=(0, 160, 200),
        triangle_negative=(214, 0, 150),
        heat_positive=(30, 150, 60),
        heat_negative=(200, 40, 40),
        text_positive=(0, 110, 140),
        text_negative=(176, 0, 122),
        names=("cyan", "magenta"),
        heat_names=("green", "red"),
    ),
    # Okabe & Ito's sky blue and orange on the dark card, their blue and vermillion below
    # them on the heatmap: on a dark base the lighter pair keeps the triangles bright.
    ("colorblind", "dark"): Signs(
        triangle_positive=(86, 180, 233),
        triangle_negative=(230, 159, 0),
        heat_positive=(0, 114, 178),
        heat_negative=(213, 94, 0),
        text_positive=(86, 180, 233),
        text_negative=(230, 159, 0),
        names=("blue", "orange"),
        heat_names=("blue", "orange"),
    ),
    # On a light base the darker pair: blue and vermillion triangles, blue and orange cells.
    ("colorblind", "light"): Signs(
        triangle_positive=(0, 114, 178),
        triangle_negative=(213, 94, 0),
        heat_positive=(0, 114, 178),
        heat_negative=(230, 159, 0),
        text_positive=(0, 94, 150),
        text_negative=(166, 70, 0),
        names=("blue", "orange"),
        heat_names=("blue", "orange"),
    ),
}


@dataclass(frozen=True, eq=False)
class Look:
    """One palette in one theme: everything a painter needs to choose a colour.

    Attributes
    ----------
    palette, theme : str
        The names (``w.palette``, ``w.theme``).
    signs : Signs
        The colours of positive and negative values.
    colours : Theme
        Everything else.

    Looks compare (and hash) by identity: :func:`look` makes one per pair of names.
    """

    palette: str
    theme: str
    signs: Signs
    colours: Theme


@functools.cache
def look(palette: str = "default", theme: str = "dark") -> Look:
    """The :class:`Look` of ``palette`` in ``theme`` (the same object for the same names).

    Raises
    ------
    ValueError
        For a palette or theme that does not exist; the message lists those that do.
    """
    if palette not in PALETTES:
        raise ValueError(f"unknown palette {palette!r}; choose one of: {', '.join(PALETTES)}")
    if theme not in THEMES:
        raise ValueError(f"unknown theme {theme!r}; choose one of: {', '.join(THEMES)}")
    return Look(palette, theme, _SIGNS[palette, theme], _THEMES[theme])


#: The first release's look: the default palette on the dark card.
DEFAULT = look()


def css_classes(chosen: Look) -> tuple[str, ...]:
    """The CSS classes that give the widget's HTML ``chosen``'s colours (none for dark and
    default: :data:`CSS` and ``widget.css`` start there)."""
    classes = []
    if chosen.theme != "dark":
        classes.append(f"qw-{chosen.theme}")
    if chosen.palette != "default":
        classes.append(f"qw-{chosen.palette}")
    return tuple(classes)


def _hex(rgb: RGB) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _signs_css(selector: str, signs: Signs) -> str:
    return (
        f"{selector} {{ --qw-cyan: {_hex(signs.text_positive)}; "
        f"--qw-magenta: {_hex(signs.text_negative)}; }}\n"
    )


def _stylesheet() -> str:
    """The palettes' text colours for each theme, from the same data as the painted ones.

    ``--qw-cyan`` and ``--qw-magenta`` are the names ``widget.css`` gave the positive and
    negative colours; they are kept so its rules need no change.
    """
    rules = []
    for (palette, theme), signs in _SIGNS.items():
        selector = ".qw-root" + "".join(f".{name}" for name in css_classes(look(palette, theme)))
        rules.append(_signs_css(selector, signs))
    return "".join(rules)


#: CSS for the palettes' text colours (appended to ``widget.css``, which holds the themes).
CSS = _stylesheet()


def relative_luminance(rgb) -> float:
    """WCAG 2 relative luminance of an sRGB colour (0-255 channels): 0 black, 1 white."""

    def channel(value: float) -> float:
        c = value / 255
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4

    r, g, b = (channel(float(v)) for v in rgb)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def contrast_ratio(first, second) -> float:
    """WCAG 2 contrast ratio of two colours, from 1 (the same) to 21 (black on white)."""
    a, b = sorted((relative_luminance(first), relative_luminance(second)), reverse=True)
    return (a + 0.05) / (b + 0.05)
