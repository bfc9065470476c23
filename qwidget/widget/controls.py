"""The control widgets: built, laid out, kept in step with the widget's traits, and showing
what the widget is doing (running, training, which tool).

:mod:`~qwidget.widget.app` wires them to the engine. Every control carries a ``qw-...`` CSS
class, so the browser tests (and curious users) can find it. Slider ranges are the ranges a
person may drag; values set from Python are checked by the widget's traits instead (see
:mod:`~qwidget.widget.traits`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import ipywidgets as widgets
from traitlets import HasTraits

from ..engine.agents import ALL_METHODS
from ..engine.world import PIT_MODES
from .reward_editing import build_cell_reward, build_reward_fields
from .running import serialized
from .views import VIEWS

if TYPE_CHECKING:  # built by the widget's beyond_widget module, which imports bind from here
    from .beyond_widget import RuleSliders

__all__ = [
    "Controls",
    "build_controls",
    "bind",
    "TOOLS",
    "TOOL_NAMES",
    "TRAIT_CONTROLS",
    "SPEED_MAX",
]

#: The edit tools: trait value, button label, CSS class suffix.
TOOLS = (
    ("wall", "Wall"),
    ("pit", "Pit"),
    ("goal", "Goal"),
    ("empty", "Empty"),
    ("reward", "Reward"),  # a cell's own reward (``reward_editing``)
)
TOOL_NAMES = tuple(name for name, _ in TOOLS)
#: The widget's traits that a control shows: trait name -> field of :class:`Controls`.
TRAIT_CONTROLS = {
    "alpha": "alpha",
    "gamma": "gamma",
    "epsilon": "epsilon",
    "speed": "speed",
    "method": "method",
    "decay_epsilon": "decay",
    "epsilon_decay": "epsilon_decay",
    "epsilon_min": "epsilon_min",
    "slip": "slip",
    "pit_mode": "pit_mode",
    "show_policy": "policy",
    "preset": "preset",
    "view": "view",
    "show_numbers": "numbers",
    "show_dp_policy": "dp_policy",
}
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
    view: widgets.Dropdown
    numbers: widgets.Checkbox
    sweep: widgets.Button
    evaluate: widgets.Button
    improve: widgets.Button
    dp_policy: widgets.Checkbox
    rules: RuleSliders
    box: widgets.Box
    rewards: dict[str, widgets.FloatText] = field(default_factory=dict)
    cell_reward: widgets.FloatText | None = None
    #: ``id()`` of the widgets an exercise locked (``authoring``): they stay disabled.
    locked: set[int] = field(default_factory=set)
    #: ``id()`` of the widgets and rows an exercise hid (``authoring``).
    hidden: set[int] = field(default_factory=set)
    training: bool = False

    def show_running(self, running: bool) -> None:
        """The Run button reads Pause while the agent runs."""
        self.run.description = "▮▮ Pause" if running else "▶ Run"
        self.run.button_style = "warning" if running else "info"

    def show_training(self, training: bool) -> None:
        """While Train N runs in the background: its button reads Stop, the progress bar shows,
        and Run, Step and the sweeps wait."""
        self.training = training
        self.progress.layout.visibility = "visible" if training else "hidden"
        self.train.description = "■ Stop" if training else "▶▶ episodes"
        self.train.button_style = "danger" if training else "warning"
        for button in self.waiting_for_training:
            button.disabled = training or id(button) in self.locked

    @property
    def waiting_for_training(self) -> tuple[widgets.Button, ...]:
        """The buttons disabled while Train N runs."""
        return (self.run, self.step, self.sweep, self.evaluate, self.improve)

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

    def show_tool(self, tool: str) -> None:
        """Highlight the edit tool in use."""
        for name, button in self.tools.items():
            button.button_style = "primary" if name == tool else ""

    def show_speed(self, milliseconds: int) -> None:
        """The speed as words beside its slider."""
        label = "fastest" if milliseconds == 0 else f"{milliseconds} ms/step"
        self.speed_label.value = f'<span class="qw-num">{label}</span>'


def bind(
    control: widgets.ValueWidget, owner: HasTraits, name: str, guard: Callable[[Callable], Callable]
) -> None:
    """Keep ``control.value`` and the trait ``owner.<name>`` equal, without ping-pong.

    A control only offers values in its own range, which lies inside the trait's, so the
    control-to-trait direction never fails. Python may set a value the control cannot show
    (α = 0.005 below the slider's 0.01); the control then clamps what it shows, and the clamped
    value must not flow back, hence the ``pushing`` flag. ``guard`` wraps the control's
    callback (errors shown in the widget, the lock held).
    """
    pushing = False

    def from_control(change) -> None:
        if not pushing and getattr(owner, name) != change["new"]:
            setattr(owner, name, change["new"])

    @serialized
    def to_control(change) -> None:
        nonlocal pushing
        if control.value != change["new"]:
            pushing = True
            try:
                control.value = change["new"]
            finally:
                pushing = False

    control.value = getattr(owner, name)
    control.observe(guard(from_control), "value")
    owner.observe(to_control, name)


def build_controls(
    preset_options: list[tuple[str, str]], preset: str, rules: RuleSliders
) -> Controls:
    """The controls with their default values; ``preset_options`` are (label, name) pairs,
    ``rules`` the sliders of the rules beyond one step (placed under α, γ and ε)."""
    dropdown = widgets.Dropdown(
        options=preset_options,
        value=preset,
        description="Environment",
        style={"description_width": "88px"},
        layout=widgets.Layout(width="262px"),
    )
    dropdown.add_class("qw-preset")
    method = widgets.Dropdown(
        options=[(label, key) for key, label in ALL_METHODS.items()],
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
    train = _button("▶▶ episodes", "qw-train", "Train that many episodes at full speed", "warning")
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
        tools[name].add_class("qw-tool")  # its swatch: the cell's glyph (panels.CSS)
    tools["reward"].tooltip = "Click a cell to give it its own reward (the number beside)"
    tools["reward"].layout.width = "112px"
    cell_reward = build_cell_reward()
    rewards, reward_row = build_reward_fields()
    restore = _button("↺ Map", "qw-restore", "Restore the environment's map; learning restarts")
    edit_label = widgets.HTML('<span class="qw-muted">Edit</span>')

    header = _row(dropdown, method, run, step, reset_agent, reset_all, gap="6px")
    sliders = _row(alpha, gamma, epsilon, speed, speed_label, gap="2px")
    pits = widgets.HTML(
        '<span class="qw-muted">pits</span>', layout=widgets.Layout(margin="0 0 0 8px")
    )
    options = _row(decay, epsilon_decay, epsilon_min, slip, pits, pit_mode, gap="2px")
    edits = _row(edit_label, *tools.values(), cell_reward, restore, policy, gap="5px")
    training = _row(episodes, train, progress, gap="5px")
    view, numbers, sweep, evaluate, improve, dp_policy, planning = _view_controls()
    box = widgets.VBox(
        [
            header,
            sliders,
            rules.row,
            options,
            reward_row,
            planning,
            _row(edits, training, gap="14px"),
        ]
    )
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
        view=view,
        numbers=numbers,
        sweep=sweep,
        evaluate=evaluate,
        improve=improve,
        dp_policy=dp_policy,
        rules=rules,
        box=box,
        rewards=rewards,
        cell_reward=cell_reward,
    )


def _view_controls() -> tuple:
    """What the grid shows (the view, the numbers) and dynamic programming's buttons."""
    view = widgets.Dropdown(
        options=[(v.label, name) for name, v in VIEWS.items()],
        value="q",
        description="View",
        style={"description_width": "38px"},
        layout=widgets.Layout(width="200px"),
    )
    view.add_class("qw-view")
    numbers = widgets.Checkbox(
        value=False, description="numbers", indent=False, layout=widgets.Layout(width="84px")
    )
    numbers.add_class("qw-numbers")
    numbers.tooltip = "Print every triangle's value"
    sweep = _button(
        "⟳ Sweep", "qw-sweep", "One Bellman optimality backup of every Q (value iteration)"
    )
    evaluate = _button("Evaluate π", "qw-evaluate", "One Bellman expectation backup of Q for π")
    improve = _button("Improve π", "qw-improve", "Make the DP policy π greedy in Q")
    dp_policy = widgets.Checkbox(
        value=False, description="show π", indent=False, layout=widgets.Layout(width="74px")
    )
    dp_policy.add_class("qw-dp-policy")
    label = widgets.HTML(
        '<span class="qw-muted">Dynamic programming</span>',
        layout=widgets.Layout(margin="0 0 0 10px"),
    )
    row = _row(view, numbers, label, sweep, evaluate, improve, dp_policy, gap="5px")
    return view, numbers, sweep, evaluate, improve, dp_policy, row
