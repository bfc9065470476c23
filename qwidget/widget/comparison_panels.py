"""The comparison widget's controls and its lines of text.

The text functions are pure (engine objects in, a small HTML string out), like those of
:mod:`~qwidget.widget.panels`; the controls reuse the single widget's slider and button
helpers (:mod:`~qwidget.widget.controls`), so both widgets look and behave alike.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from html import escape

import ipywidgets as widgets

from ..engine.agents import ALL_METHODS
from ..engine.comparison import LAST_EPISODES, Comparison, Repeat, Route
from . import panels
from .comparison_curve import METHOD_COLOURS
from .controls import SPEED_MAX, _button, _row, _slider

__all__ = [
    "ComparisonControls",
    "build_comparison_controls",
    "column_title_html",
    "summary_html",
    "repeat_html",
    "curve_title_html",
    "ROUTE_WORDS",
    "status_html",
]

#: How a greedy route's kind reads in the text.
ROUTE_WORDS = {"safe": "safe route", "edge": "along the edge", "none": "reaches no goal"}


def _label(method: str) -> str:
    return ALL_METHODS.get(method, method)


def _swatch(index: int) -> str:
    colour = METHOD_COLOURS[index % len(METHOD_COLOURS)]
    return (
        f'<span class="qw-swatch" style="background:{colour};width:18px;height:4px;'
        'vertical-align:3px"></span>'
    )


def _minus(value: float) -> str:
    text = f"{value:.1f}"
    return "0.0" if text in ("-0.0", "0.0") else text.replace("-", "−")


def column_title_html(method: str, index: int) -> str:
    """The heading above a method's grid, with the colour of its line in the curve."""
    return f'<div class="qw-h qw-compare-title">{_swatch(index)} {escape(_label(method))}</div>'


def _route_text(route: Route) -> str:
    notes = [] if route.length is None else [ROUTE_WORDS[route.kind]]
    if route.ties:  # one of several equally good paths, not yet what Q settled on
        notes.append(f"ties in {route.ties} cell{'s' if route.ties != 1 else ''}")
    said = f" ({'; '.join(notes)})" if notes else ""
    if route.length is None:
        return f"greedy path: reaches no goal{said}"
    moves = "move" if route.length == 1 else "moves"
    return f"greedy path {route.length} {moves}{said}"


def summary_html(comparison: Comparison) -> str:
    """One line: each method's mean reward over its last 100 episodes and its greedy path."""
    parts = []
    routes, rewards = comparison.routes(), comparison.last_rewards()
    for index, (method, route, reward) in enumerate(
        zip(comparison.methods, routes, rewards, strict=True)
    ):
        sim = comparison.simulations[index]
        window = min(LAST_EPISODES, sim.episode_rewards.size)
        if reward is None:
            mean = "no episode finished yet"
        else:
            mean = (
                f"mean reward over the last {window} episode{'s' if window != 1 else ''} "
                f'<span class="qw-num">{_minus(reward)}</span>'
            )
        parts.append(
            f"<span>{_swatch(index)} <b>{escape(_label(method))}</b>: {mean}, "
            f"{_route_text(route)}</span>"
        )
    return '<div class="qw-compare-summary">' + " · ".join(parts) + "</div>"


def repeat_html(result: Repeat | None, parameters: str = "") -> str:
    """The Repeat's result in words, or how to get one."""
    if result is None:
        return (
            '<div class="qw-muted qw-compare-repeat">One run proves nothing: Repeat trains '
            "k fresh seeded runs of each method and draws their mean (dashed) with a band of ± "
            "one standard error.</div>"
        )
    head = f"{result.runs} runs × {result.episodes} episodes"
    if parameters:
        head += f" ({parameters})"
    return (
        f'<div class="qw-compare-repeat"><b>Repeat, {escape(head)}:</b> '
        f"{escape(result.describe())}</div>"
    )


def curve_title_html(window: int) -> str:
    """The learning curve's heading: what the solid and the dashed lines are."""
    return (
        '<div class="qw-h">Learning curves <span class="qw-muted">· reward per episode, '
        f"{window}-episode average: solid lines this run, dashed lines a Repeat's mean with "
        "± 1 standard error shaded</span></div>"
    )


def status_html(message: str = "", warn: bool = False) -> str:
    """The status line beside the title; without a message, what the buttons do."""
    if not message:
        return (
            '<span class="qw-muted">Run, Step and Train drive every agent at once, with the '
            "same random numbers; Repeat trains many fresh runs.</span>"
        )
    return panels.status_html(message, warn)


@dataclass
class ComparisonControls:
    """The comparison widget's controls, and ``box``, the panel holding them."""

    preset: widgets.Dropdown
    run: widgets.Button
    step: widgets.Button
    reset_all: widgets.Button
    episodes: widgets.BoundedIntText
    train: widgets.Button
    progress: widgets.IntProgress
    alpha: widgets.FloatSlider
    gamma: widgets.FloatSlider
    epsilon: widgets.FloatSlider
    speed: widgets.IntSlider
    speed_label: widgets.HTML
    policy: widgets.Checkbox
    runs: widgets.BoundedIntText
    repeat_episodes: widgets.BoundedIntText
    repeat: widgets.Button
    box: widgets.Box

    def show_running(self, running: bool) -> None:
        """The Run button reads Pause while the agents run."""
        self.run.description = "▮▮ Pause" if running else "▶ Run"
        self.run.button_style = "warning" if running else "info"

    def show_training(self, training: bool) -> None:
        """While Train N runs: its button reads Stop, the progress bar shows, Run, Step and
        Repeat wait."""
        self.progress.layout.visibility = "visible" if training else "hidden"
        self.train.description = "■ Stop" if training else "▶▶ episodes"
        self.train.button_style = "danger" if training else "warning"
        for button in (self.run, self.step, self.repeat):
            button.disabled = training

    def show_progress(self, done: int, total: int) -> None:
        """``done`` of ``total`` episodes trained."""
        self.progress.max, self.progress.value = max(1, total), done

    @contextlib.contextmanager
    def progress_shown(self, total: int) -> Iterator[Callable[[int, int], None]]:
        """The progress bar shown while inside; yields a ``progress(done, total)`` callback."""
        self.show_progress(0, total)
        self.progress.layout.visibility = "visible"
        try:
            yield self.show_progress
        finally:
            self.progress.layout.visibility = "hidden"

    def show_speed(self, milliseconds: int) -> None:
        """The speed as words beside its slider."""
        label = "fastest" if milliseconds == 0 else f"{milliseconds} ms/step"
        self.speed_label.value = f'<span class="qw-num">{label}</span>'


def _count(value: int, low: int, high: int, description: str, css: str, width: str):
    box = widgets.BoundedIntText(
        value=value,
        min=low,
        max=high,
        step=1,
        description=description,
        style={"description_width": "initial"},
        layout=widgets.Layout(width=width),
    )
    box.add_class(css)
    return box


def build_comparison_controls(
    preset_options: list[tuple[str, str]], preset: str, runs: int
) -> ComparisonControls:
    """The controls with their first values; ``preset_options`` are (label, name) pairs."""
    dropdown = widgets.Dropdown(
        options=preset_options,
        value=preset,
        description="Environment",
        style={"description_width": "88px"},
        layout=widgets.Layout(width="262px"),
    )
    dropdown.add_class("qw-preset")
    run = _button(
        "▶ Run", "qw-run", "Run every agent continuously (again to pause)", "info", "92px"
    )
    step = _button("Step", "qw-step", "One step of every agent", "", "64px")
    reset_all = _button(
        "Reset All", "qw-reset-all", "Forget everything every agent learned", "danger"
    )
    episodes = _count(500, 1, 100_000, "Train", "qw-episodes", "124px")
    train = _button("▶▶ episodes", "qw-train", "Train every agent that many episodes", "warning")
    progress = widgets.IntProgress(
        value=0, min=0, max=1, layout=widgets.Layout(width="90px", visibility="hidden")
    )
    progress.add_class("qw-progress")
    alpha = _slider("α", 0.5, 0.01, 1.0, 0.01, "qw-alpha", width="196px")
    gamma = _slider("γ", 1.0, 0.0, 1.0, 0.01, "qw-gamma", width="196px")
    epsilon = _slider("ε", 0.1, 0.0, 1.0, 0.01, "qw-epsilon", width="196px")
    speed = widgets.IntSlider(
        value=200,
        min=0,
        max=SPEED_MAX,
        step=10,
        description="Speed",
        readout=False,
        style={"description_width": "44px"},
        layout=widgets.Layout(width="160px"),
    )
    speed.add_class("qw-speed")
    speed_label = widgets.HTML(layout=widgets.Layout(width="84px"))
    speed_label.add_class("qw-speed-label")
    policy = widgets.Checkbox(
        value=False, description="show policy", indent=False, layout=widgets.Layout(width="104px")
    )
    policy.add_class("qw-policy")
    runs_box = _count(runs, 1, 1000, "Repeat", "qw-repeat-runs", "124px")
    runs_box.tooltip = "Fresh seeded runs per method"
    repeat_episodes = _count(500, 1, 100_000, "runs ×", "qw-repeat-episodes", "132px")
    repeat = _button(
        "episodes ⟳",
        "qw-repeat",
        "Train that many fresh runs of each method (batch engine) and show their mean",
        "primary",
    )
    header = _row(dropdown, run, step, reset_all, episodes, train, progress, gap="6px")
    sliders = _row(alpha, gamma, epsilon, speed, speed_label, policy, gap="2px")
    repeating = _row(runs_box, repeat_episodes, repeat, gap="5px")
    box = widgets.VBox([header, sliders, repeating])
    box.add_class("qw-controls")
    return ComparisonControls(
        preset=dropdown,
        run=run,
        step=step,
        reset_all=reset_all,
        episodes=episodes,
        train=train,
        progress=progress,
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        speed=speed,
        speed_label=speed_label,
        policy=policy,
        runs=runs_box,
        repeat_episodes=repeat_episodes,
        repeat=repeat,
        box=box,
    )
