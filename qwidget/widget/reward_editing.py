"""Rewards in the widget: ``w.rewards`` with its number fields, and the Reward edit tool.

``w.rewards = qw.Rewards(step=-0.04, goal=1, pit=-1)`` changes what every kind of move pays;
the "Reward" tool gives one clicked cell a reward of its own (the number field beside the tool
buttons), as ``GridWorld.from_text(..., cell_rewards=...)`` does: a DiscountGrid with exits
worth +1 and +10 is built by clicking. Worlds are immutable, so each change is a new world
(``world.replace``) handed to the simulation as a map edit is (``Simulation.set_world``): Q
is kept and the agent relearns from there, and Q* (the views' cache, which compares worlds by
identity) is worked out afresh for the new rules. The rewards are part of the world, so
``save`` and ``load`` keep them.
"""

from __future__ import annotations

import ipywidgets as widgets
from traitlets import HasTraits, observe

from ..engine.world import Cell, GridWorld, Rewards
from .running import entry
from .traits import RewardRules, refusing

__all__ = [
    "REWARD_FIELDS",
    "RewardEditing",
    "build_cell_reward",
    "build_reward_fields",
    "cell_reward_message",
    "rewards_text",
    "with_cell_reward",
]

#: The fields of ``Rewards`` and the label of each number field.
REWARD_FIELDS = {"step": "step", "wall": "wall", "pit": "pit", "goal": "goal", "noise": "noise σ"}
_TOOLTIPS = {
    "step": "What a move into an empty cell or the start pays",
    "wall": "What bumping into a wall or the edge pays (the agent stays)",
    "pit": "What falling into a pit pays",
    "goal": "What reaching a goal pays",
    "noise": "σ of the noise added to every reward paid (0: none)",
}


def build_reward_fields() -> tuple[dict[str, widgets.FloatText], widgets.HBox]:
    """One number field per field of ``Rewards`` (the seed's defaults), and their row."""
    fields = {}
    defaults = Rewards()
    for name, label in REWARD_FIELDS.items():
        field = widgets.FloatText(
            value=getattr(defaults, name),
            description=label,
            step=1.0 if name != "noise" else 0.1,
            style={"description_width": "initial"},
            layout=widgets.Layout(width="112px" if name != "noise" else "104px"),
        )
        field.tooltip = _TOOLTIPS[name]
        field.add_class(f"qw-reward-{name}")
        fields[name] = field
    title = widgets.HTML('<span class="qw-muted">Rewards</span>')
    row = widgets.HBox(
        [title, *fields.values()],
        layout=widgets.Layout(align_items="center", grid_gap="4px", flex_flow="row wrap"),
    )
    return fields, row


def build_cell_reward() -> widgets.FloatText:
    """The Reward tool's number field: what a clicked cell will pay on entering."""
    field = widgets.FloatText(
        value=10.0,
        description="pays",
        style={"description_width": "initial"},
        layout=widgets.Layout(width="96px"),
    )
    field.tooltip = "With the Reward tool, a click gives the cell this reward of its own"
    field.add_class("qw-cell-reward")
    return field


def rewards_text(rewards: Rewards) -> str:
    """``Rewards now: step -1, wall -5, pit -100, goal 10`` (and the noise, if any)."""
    paid = ", ".join(f"{name} {value:g}" for name, value in rewards.as_dict().items())
    return f"Rewards now: {paid}"


def with_cell_reward(world: GridWorld, x: int, y: int, reward: float | None) -> GridWorld:
    """``world`` with cell (x, y)'s own reward set to ``reward`` (None: removed).

    Raises
    ------
    ValueError
        From the world's checks: off the grid, a wall, or no finite reward in range.
    """
    own = dict(world.cell_rewards)
    if reward is None:
        own.pop((int(x), int(y)), None)
    else:
        own[(int(x), int(y))] = reward
    return world.replace(cell_rewards=own)


def cell_reward_message(world: GridWorld, x: int, y: int) -> str:
    """What cell (x, y) pays now, in words for the status line."""
    kind = world.cell(x, y).name.lower()
    pays = f"{world.cell_reward(x, y):+g}"
    if (x, y) in world.cell_rewards:
        return f"({x},{y}) now pays {pays} on entering (its own reward); Q is kept."
    article = "an" if kind[0] in "aeiou" else "a"
    return f"({x},{y}) pays what {article} {kind} cell pays again ({pays}); Q is kept."


class RewardEditing(HasTraits):
    """``w.rewards``, ``set_cell_reward`` and the Reward tool (``QLearningWidget`` has them).

    They use the widget's ``_simulation``, ``_ui``, ``_ready``, ``panels`` and ``render()``.
    """

    rewards = RewardRules(help="What each kind of move pays: a qw.Rewards (or a dict of it).")

    @observe("rewards")
    @entry
    def _on_rewards(self, change) -> None:
        fields = getattr(getattr(self, "_ui", None), "rewards", {})
        for name, field in fields.items():
            self._showing_rewards = True  # the fields follow the trait; no echo back
            try:
                field.value = getattr(change["new"], name)
            finally:
                self._showing_rewards = False
        if getattr(self, "_ready", False) and self._simulation.world.rewards != change["new"]:
            self._simulation.set_world(self._simulation.world.replace(rewards=change["new"]))
            self.panels.say(f"{rewards_text(change['new'])}: Q is kept, the agent relearns.")
            self.render()

    def _wire_rewards(self, guard) -> None:
        """The number fields set ``rewards``; a refused value is put back, with the reason."""
        self._showing_rewards = False
        for name, field in self._ui.rewards.items():
            field.value = getattr(self.rewards, name)
            field.observe(
                guard(lambda change, name=name: self._reward_typed(name, change)), "value"
            )

    def _reward_typed(self, name: str, change) -> None:
        if self._showing_rewards or getattr(self.rewards, name) == change["new"]:
            return
        try:
            self.rewards = {**self.rewards.as_dict(), name: change["new"]}
        except ValueError as error:
            self._showing_rewards = True
            try:
                change["owner"].value = change["old"]
            finally:
                self._showing_rewards = False
            kept = rewards_text(self.rewards).replace("Rewards now: ", "")
            self.panels.say(f"Refused: {error}; the rewards stay {kept}.", warn=True)

    @entry
    def set_cell_reward(self, x: int, y: int, reward: float | None) -> float:
        """Give cell ``(x, y)`` a reward of its own for entering it (None: remove it).

        The Reward edit tool does this with the value of its number field. A goal or pit
        keeps its terminal rule; a wall has no reward of its own (the agent never enters
        it). Q is kept, Q* is worked out afresh, and ``save`` keeps the cell's reward.

        Returns
        -------
        float
            What entering the cell pays now (``world.cell_reward(x, y)``).

        Raises
        ------
        InvalidValue
            Off the grid, for a wall, or for a reward that is not a finite number in range;
            nothing changes then.
        """
        with refusing():
            world = with_cell_reward(self._simulation.world, x, y, reward)
        if world != self._simulation.world:
            self._simulation.set_world(world)
            self.render()
        return world.cell_reward(x, y)

    def _reward_clicked(self, x: int, y: int) -> None:
        """The Reward tool on cell (x, y): its own reward becomes the field's value, or,
        if it already is that value, goes back to what its kind pays."""
        world, value = self._simulation.world, float(self._ui.cell_reward.value)
        same = world.cell_rewards.get((x, y)) == value
        if world.cell(x, y) == Cell.WALL:
            self.panels.say(f"({x},{y}) is a wall: the agent never enters it.", warn=True)
            return
        try:
            self.set_cell_reward(x, y, None if same else value)
        except ValueError as error:
            self.panels.say(f"Refused: {error}.", warn=True)
            return
        self.panels.say(cell_reward_message(self._simulation.world, x, y))
