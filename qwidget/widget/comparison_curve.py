"""The comparison's learning curve: one line per method, and a Repeat's mean with its band.

:func:`comparison_geometry` is pure (rewards in, pixel polylines out), so it is tested without
a browser; :class:`ComparisonCurve` sends the result in a few calls inside one ``frame``.

Every line is the moving average over ``window`` episodes (as the single widget's bright
line), so the methods can be told apart at a glance. The band of a Repeat is its mean ± one
standard error over the runs (``Repeat.band``), averaged over the same window. The first
episodes of a run cost far more than the later ones (a fresh agent wanders for hundreds of
steps); the vertical range covers the episodes after the first ``window`` (when there are
more), and what lies below is drawn on the bottom edge, so the part worth comparing is not
squashed into a few pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from ipycanvas import Canvas

from .canvas import TEXT_FONT, frame
from .panels import CURVE_WINDOW

__all__ = ["METHOD_COLOURS", "CurveLines", "ComparisonCurve", "comparison_geometry", "smoothed"]

#: One colour per grid and line, in the order of the methods: Okabe and Ito's palette, told
#: apart also with a colour-vision deficiency, and bright enough on the dark background.
METHOD_COLOURS = ("#56b4e9", "#e69f00", "#cc79a7", "#5fd3a8")
_EMPTY = np.zeros((0, 2), dtype=np.float32)


def smoothed(values: np.ndarray, window: int) -> np.ndarray:
    """The running mean of ``values`` over the last ``window`` entries (fewer at the start)."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return values
    cumulative = np.concatenate([[0.0], np.cumsum(values)])
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    ends = np.arange(1, len(values) + 1)
    return (cumulative[ends] - cumulative[ends - counts]) / counts


@dataclass(frozen=True)
class CurveLines:
    """Pixel geometry of the comparison curve.

    Attributes
    ----------
    live : tuple of numpy.ndarray
        One ``(k, 2)`` polyline per method (empty before its first episode).
    means : tuple of numpy.ndarray
        The Repeat's mean curve per method (empty without a Repeat).
    bands : tuple of numpy.ndarray
        The Repeat's band per method as one closed ``(2k, 2)`` polygon (upper edge, then the
        lower edge back), empty without a Repeat.
    low, high : float
        The reward range plotted.
    episodes : int
        The episodes the horizontal axis spans.
    zero : float or None
        The y pixel of reward 0, if it is in the range.
    """

    live: tuple[np.ndarray, ...]
    means: tuple[np.ndarray, ...]
    bands: tuple[np.ndarray, ...]
    low: float
    high: float
    episodes: int
    zero: float | None


def comparison_geometry(
    live: Sequence[np.ndarray],
    box: tuple[float, float, float, float],
    mean: np.ndarray | None = None,
    band: np.ndarray | None = None,
    window: int = CURVE_WINDOW,
) -> CurveLines:
    """Place the curves in ``box`` = (left, top, width, height) pixels.

    Parameters
    ----------
    live : sequence of numpy.ndarray
        Each method's reward per finished episode (lengths may differ).
    mean, band : numpy.ndarray, optional
        ``(methods, episodes)`` a Repeat's mean curve and its standard error.
    window : int
        Episodes each line averages.
    """
    left, top, width, height = box
    lines = [smoothed(rewards, window) for rewards in live]
    uppers, lowers, centres = [], [], []
    if mean is not None:
        for row, spread in zip(mean, band, strict=True):
            centres.append(smoothed(row, window))
            uppers.append(smoothed(row + spread, window))
            lowers.append(smoothed(row - spread, window))
    everything = [*lines, *uppers, *lowers]
    episodes = max((len(line) for line in everything), default=0)
    # The range leaves out each curve's first ``window`` episodes when it has more.
    shown = [line[window:] if len(line) > window else line for line in everything]
    shown = [line for line in shown if len(line)]
    if shown:
        low = float(min(line.min() for line in shown))
        high = float(max(line.max() for line in shown))
    else:
        low, high = -1.0, 0.0
    low, high = min(low, 0.0), max(high, 0.0)
    if high - low < 1e-9:
        low = high - 1.0
    columns = max(1, episodes - 1)

    def place(values: np.ndarray) -> np.ndarray:
        if len(values) == 0:
            return _EMPTY
        xs = left + np.arange(len(values)) * (width / columns)
        ys = top + height * (high - np.clip(values, low, high)) / (high - low)
        return np.stack([xs, ys], axis=1).astype(np.float32)

    bands = tuple(
        np.concatenate([place(upper), place(lower)[::-1]])
        for upper, lower in zip(uppers, lowers, strict=True)
    )
    zero = top + height * high / (high - low) if low <= 0.0 <= high else None
    return CurveLines(
        live=tuple(place(line) for line in lines),
        means=tuple(place(centre) for centre in centres),
        bands=bands,
        low=low,
        high=high,
        episodes=episodes,
        zero=zero,
    )


def _rgba(colour: str, alpha: float) -> str:
    red, green, blue = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
    return f"rgba({red}, {green}, {blue}, {alpha:g})"


class ComparisonCurve:
    """Paints :func:`comparison_geometry` on one canvas of fixed size."""

    def __init__(self, width: int = 600, height: int = 170, window: int = CURVE_WINDOW) -> None:
        self.window = window
        self.canvas = Canvas(width=width, height=height)
        self.canvas.layout.width = f"{width}px"
        self.canvas.layout.height = f"{height}px"
        self.canvas.add_class("qw-compare-curve")
        self.box = (48.0, 12.0, width - 60.0, height - 34.0)

    def paint(
        self,
        live: Sequence[np.ndarray],
        mean: np.ndarray | None = None,
        band: np.ndarray | None = None,
    ) -> CurveLines:
        """Redraw the whole curve; returns what was drawn (for tests)."""
        lines = comparison_geometry(live, self.box, mean, band, self.window)
        c, (left, top, width, height) = self.canvas, self.box
        with frame(c):
            c.clear()
            c.fill_style = "#12151d"
            c.fill_rect(0, 0, c.width, c.height)
            c.stroke_style = "#2c3348"
            c.line_width = 1
            c.stroke_rect(left - 0.5, top - 0.5, width + 1, height + 1)
            c.font = f"11px {TEXT_FONT}"
            c.fill_style = "#9aa3b8"
            if lines.episodes == 0:
                c.text_align = "center"
                c.text_baseline = "middle"
                c.fill_text(
                    "The curves start after the first episode (or a Repeat).",
                    left + width / 2,
                    top + height / 2,
                )
                return lines
            if lines.zero is not None:
                c.stroke_style = "#3a4259"
                c.stroke_line(left, lines.zero, left + width, lines.zero)
            c.line_join = "round"
            for colour, polygon in zip(METHOD_COLOURS, lines.bands, strict=False):
                if len(polygon) > 2:
                    c.fill_style = _rgba(colour, 0.22)
                    c.fill_polygon(polygon)
            c.line_width = 1.5
            c.set_line_dash([5, 4])
            for colour, points in zip(METHOD_COLOURS, lines.means, strict=False):
                if len(points) > 1:
                    c.stroke_style = colour
                    c.stroke_lines(points)
            c.set_line_dash([])
            c.line_width = 2
            for colour, points in zip(METHOD_COLOURS, lines.live, strict=False):
                c.stroke_style = colour
                c.fill_style = colour
                if len(points) > 1:
                    c.stroke_lines(points)
                elif len(points) == 1:
                    c.fill_circle(float(points[0, 0]), float(points[0, 1]), 2.5)
            c.fill_style = "#9aa3b8"
            c.text_align = "right"
            c.text_baseline = "middle"
            c.fill_text(f"{lines.high:.4g}", left - 5, top)
            c.fill_text(f"{lines.low:.4g}", left - 5, top + height)
            if lines.zero is not None and top + 10 < lines.zero < top + height - 10:
                c.fill_text("0", left - 5, lines.zero)
            c.text_baseline = "top"
            c.text_align = "left"
            c.fill_text("episode 1", left, top + height + 6)
            c.text_align = "right"
            c.fill_text(f"episode {lines.episodes}", left + width, top + height + 6)
        return lines
