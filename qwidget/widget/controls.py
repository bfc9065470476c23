"""The control widgets, built and laid out; :mod:`~qwidget.widget.app` wires them to the engine.

Every control carries a ``qw-...`` CSS class, so the browser tests (and curious users) can
find it. Slider ranges are the ranges a person may drag; values set from Python are checked by
the widget's traits instead (see ``QLearningWidget``).
"""

from __future__ import annotations

from dataclasses import dataclass

import ipywidgets as widgets

from ..engine.agents import METHODS
from ..engine.world import PIT_MODES

__all__ = ["Controls", "build_controls", "TOOLS", "SPEED_MAX"]

#: The edit tools: trait value, button label, CSS class suffix.
TOOLS = (("wall", "🧱 Wall"), ("pit", "💀 Pit"), ("goal", "🏆 Goal"), ("empty", "⬜ Empty"))
#: The slowest speed on the slider, in milliseconds per step.
SPEED_MAX = 1000

_COMPACT = {"description_width": "26px"}
_WIDE = {"description_width": "78px"}


def _slider(description, value, low, high, step, css, style=_COMPACT, width="218px", fmt=".2f"):
    slider = widgets.FloatSlider(
        value=value,
        min=low,
        max=high,
        step=step,
        description=description,
        readout_format=fmt,
        continuous_update=True,
        style=style,
        layout=widgets.Layout(width=width),
    )
    slider.add_class(css)
    return slider


def _button(description, css, tooltip, style="", width="auto", icon=""):
    button = widgets.Button(
        description=description,
        tooltip=tooltip,
        button_style=style,
        icon=icon,
        layout=widgets.Layout(width=width, min_width="64px"),
    )
    button.add_class(css)
    return button


def _row(*children, gap="8px", align="center", **layout):
    return widgets.HBox(
        list(children),
        layout=widgets.Layout(align_items=align, grid_gap=gap, flex_flow="row wrap", **layout),
    )


@dataclass
class Controls:
    """Every control of the widget, and ``box``, the laid-out panel holding them."""

    preset: widgets.Dropdown
    method: widgets.Dropdown
    run: widgets.Button
    step: widgets.Button
    reset_agent: widgets.Button
    reset_all: widgets.Button
    episodes: widgets.BoundedIntText
    train: widgets.Button
    progress: widgets.IntProgress
    alpha: widgets.FloatSlider
    gamma: widgets.FloatSlider
    epsilon: widgets.FloatSlider
    speed: widgets.IntSlider
    speed_label: widgets.HTML
    decay: widgets.Checkbox
    epsilon_decay: widgets.FloatSlider
    epsilon_min: widgets.FloatSlider
    slip: widgets.FloatSlider
    pit_mode: widgets.ToggleButtons
    policy: widgets.Checkbox
    tools: dict[str, widgets.Button]
    restore: widgets.Button
    box: widgets.Box


def build_controls(preset_options: list[tuple[str, str]], preset: str) -> Controls:
    """The controls with their default values; ``preset_options`` are (label, name) pairs."""
    dropdown = widgets.Dropdown(
        options=preset_options,
        value=preset,
        description="Environment",
        style={"description_width": "88px"},
        layout=widgets.Layout(width="262px"),
    )
    dropdown.add_class("qw-preset")
    method = widgets.Dropdown(
        options=[(label, key) for key, label in METHODS.items()],
        value="q-learning",
        description="Algorithm",
        style={"description_width": "64px"},
        layout=widgets.Layout(width="226px"),
    )
    method.add_class("qw-method")

    run = _button("▶ Run", "qw-run", "Run continuously (press again to pause)", "info", "92px")
    step = _button("Step", "qw-step", "Take one step and show its arithmetic", "", "64px")
    reset_agent = _button("↺ Agent", "qw-reset-agent", "Agent back to the start; Q is kept")
    reset_all = _button("Reset All", "qw-reset-all", "Forget everything learned", "danger")
    episodes = widgets.BoundedIntText(
        value=500,
        min=1,
        max=100_000,
        step=100,
        description="Train",
        style={"description_width": "38px"},
        layout=widgets.Layout(width="114px"),
    )
    episodes.add_class("qw-episodes")
    train = _button("⚡ episodes", "qw-train", "Train that many episodes at full speed", "warning")
    progress = widgets.IntProgress(
        value=0, min=0, max=1, layout=widgets.Layout(width="90px", visibility="hidden")
    )
    progress.add_class("qw-progress")

    alpha = _slider("α", 0.1, 0.01, 1.0, 0.01, "qw-alpha", width="196px")
    gamma = _slider("γ", 0.9, 0.0, 1.0, 0.01, "qw-gamma", width="196px")
    epsilon = _slider("ε", 0.3, 0.0, 1.0, 0.01, "qw-epsilon", width="196px")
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

    decay = widgets.Checkbox(
        value=False, description="decay ε", indent=False, layout=widgets.Layout(width="72px")
    )
    decay.add_class("qw-decay")
    epsilon_decay = _slider(
        "×", 0.99, 0.9, 1.0, 0.001, "qw-decay-rate", {"description_width": "12px"}, "156px", ".3f"
    )
    epsilon_decay.tooltip = "ε is multiplied by this after every episode"
    epsilon_min = _slider(
        "floor", 0.01, 0.0, 0.5, 0.01, "qw-epsilon-min", {"description_width": "32px"}, "166px"
    )
    slip = _slider("slip", 0.0, 0.0, 1.0, 0.01, "qw-slip", {"description_width": "26px"}, "170px")
    pit_mode = widgets.ToggleButtons(
        options=[(mode, mode) for mode in PIT_MODES],
        value="terminal",
        tooltips=["a pit ends the episode", "a pit sends the agent back to the start"],
        style={"button_width": "72px"},
    )
    pit_mode.add_class("qw-pit-mode")
    policy = widgets.Checkbox(
        value=False, description="show policy", indent=False, layout=widgets.Layout(width="104px")
    )
    policy.add_class("qw-policy")

    tools = {}
    for name, label in TOOLS:
        tools[name] = _button(label, f"qw-tool-{name}", f"Click cells to toggle {name}", "", "84px")
    restore = _button("↺ Map", "qw-restore", "Restore the environment's map; learning restarts")
    edit_label = widgets.HTML('<span class="qw-muted">Edit</span>')

    header = _row(dropdown, method, run, step, reset_agent, reset_all, gap="6px")
    sliders = _row(alpha, gamma, epsilon, speed, speed_label, gap="2px")
    pits = widgets.HTML(
        '<span class="qw-muted">pits</span>', layout=widgets.Layout(margin="0 0 0 8px")
    )
    options = _row(decay, epsilon_decay, epsilon_min, slip, pits, pit_mode, gap="2px")
    edits = _row(edit_label, *tools.values(), restore, policy, gap="5px")
    training = _row(episodes, train, progress, gap="5px")
    box = widgets.VBox([header, sliders, options, _row(edits, training, gap="14px")])
    box.add_class("qw-controls")
    return Controls(
        preset=dropdown,
        method=method,
        run=run,
        step=step,
        reset_agent=reset_agent,
        reset_all=reset_all,
        episodes=episodes,
        train=train,
        progress=progress,
        alpha=alpha,
        gamma=gamma,
        epsilon=epsilon,
        speed=speed,
        speed_label=speed_label,
        decay=decay,
        epsilon_decay=epsilon_decay,
        epsilon_min=epsilon_min,
        slip=slip,
        pit_mode=pit_mode,
        policy=policy,
        tools=tools,
        restore=restore,
        box=box,
    )
