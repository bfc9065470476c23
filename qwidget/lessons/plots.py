"""Plots the lessons show: learning curves and value maps (matplotlib, imported when used)."""

from __future__ import annotations

import numpy as np

from ..engine.world import GridWorld

__all__ = ["moving_average", "learning_curves", "value_map"]


def moving_average(values, window: int) -> np.ndarray:
    """The mean of each run of ``window`` consecutive values (shorter at the start)."""
    values = np.asarray(values, dtype=float)
    if window < 1:
        raise ValueError(f"window must be a positive integer, got {window!r}")
    totals = np.cumsum(np.insert(values, 0, 0.0))
    counts = np.minimum(np.arange(1, len(values) + 1), window)
    return (totals[1:] - totals[np.maximum(0, np.arange(1, len(values) + 1) - window)]) / counts


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - depends on the installation
        raise ImportError("plots need matplotlib: pip install 'qwidget[lab]'") from None
    return plt


def learning_curves(
    curves: dict[str, np.ndarray],
    window: int = 10,
    title: str = "",
    ylabel: str = "reward per episode",
    ylim: tuple[float, float] | None = None,
    xlabel: str = "episode",
):
    """One line per named curve, smoothed by a moving average of ``window`` episodes.

    Value ``i`` of a curve is drawn at ``i + 1``: the first episode (or step) is number 1.
    Returns the matplotlib ``Figure`` (Jupyter shows it; nothing else is printed).
    """
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 3.6))
    for label, values in curves.items():
        smoothed = moving_average(values, window)
        axes.plot(np.arange(1, len(smoothed) + 1), smoothed, label=label, linewidth=1.6)
    axes.set_xlabel(xlabel)
    axes.set_ylabel(ylabel if window == 1 else f"{ylabel}\n(mean of {window})")
    if ylim is not None:
        axes.set_ylim(*ylim)
    if title:
        axes.set_title(title)
    axes.grid(alpha=0.3)
    if len(curves) > 1:
        axes.legend()
    figure.tight_layout()
    plt.close(figure)
    return figure


def value_map(world: GridWorld, values: np.ndarray, title: str = "", fmt: str = "{:.1f}"):
    """A heatmap of one number per cell (V = max Q, say), printed in each open cell.

    Walls are grey; terminal cells are labelled with their kind.
    """
    plt = _pyplot()
    values = np.asarray(values, dtype=float).reshape(world.rows, world.cols)
    shown = np.where(world.open_states.reshape(values.shape), values, np.nan)
    figure, axes = plt.subplots(figsize=(0.9 * world.cols + 1.6, 0.9 * world.rows + 0.6))
    limit = float(np.nanmax(np.abs(shown))) if np.any(np.isfinite(shown)) else 1.0
    image = axes.imshow(shown, cmap="RdYlGn", vmin=-limit, vmax=limit)
    labels = {"wall": "wall", "goal": "goal", "pit": "pit"}
    for y in range(world.rows):
        for x in range(world.cols):
            kind = world.cell(x, y).name.lower()
            state = world.state_of(x, y)
            text = None if world.open_states[state] else labels.get(kind)
            text = text or fmt.format(values[y, x])
            axes.text(x, y, text, ha="center", va="center", fontsize=8)
    axes.set_xticks(range(world.cols))
    axes.set_yticks(range(world.rows))
    axes.set_xlabel("x")
    axes.set_ylabel("y")
    if title:
        axes.set_title(title)
    figure.colorbar(image, ax=axes, shrink=0.8)
    figure.tight_layout()
    plt.close(figure)
    return figure
