"""The widget's parameters and the engine's objects, both ways; no widget library needed.

The traits of :class:`~qwidget.widget.app.QLearningWidget` describe a learner (α, γ, ε, the
method, ε decay) and the rules of a world (slip, what a pit does). This module builds a fresh
:class:`~qwidget.engine.simulation.Simulation` from them, reads them back from a given one,
and says which preset a world is an unedited copy of.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from ..engine import presets
from ..engine.agents import METHODS, QLearner
from ..engine.simulation import Simulation
from ..engine.world import GridWorld

__all__ = [
    "CUSTOM",
    "METHOD_LABELS",
    "Learning",
    "apply",
    "preset_names",
    "preset_of",
    "max_steps_of",
    "new_simulation",
    "preset_options",
]

#: The preset name of a world that is no unedited preset.
CUSTOM = "Custom"
#: The algorithm's names as the dropdown shows them, accepted for ``method`` too.
METHOD_LABELS = {label: key for key, label in METHODS.items()}


@dataclass(frozen=True)
class Learning:
    """What the widget's traits say about the learner (the fields are the traits' names).

    ``epsilon`` is the starting ε (the slider's); with ``decay_epsilon`` off,
    ``epsilon_decay`` and ``epsilon_min`` are kept for when it is turned on again, but do not
    apply.
    """

    alpha: float
    gamma: float
    epsilon: float
    method: str
    decay_epsilon: bool
    epsilon_decay: float
    epsilon_min: float

    @classmethod
    def of_traits(cls, owner: object) -> Learning:
        """The settings the traits of ``owner`` (a widget) hold."""
        return cls(**{field.name: getattr(owner, field.name) for field in fields(cls)})

    def traits(self) -> dict[str, object]:
        """Trait name -> value."""
        return asdict(self)

    def decay_params(self) -> dict[str, float]:
        """The learner's ``epsilon_decay`` and ``epsilon_min`` for these settings."""
        if not self.decay_epsilon:
            return {"epsilon_decay": 1.0, "epsilon_min": 0.0}
        # A floor above the chosen ε would make "decay" raise ε after the first episode.
        return {
            "epsilon_decay": self.epsilon_decay,
            "epsilon_min": min(self.epsilon_min, self.epsilon),
        }

    def learner(self, world: GridWorld, seed: int | None) -> QLearner:
        """A fresh learner for ``world`` with these settings."""
        return QLearner(
            world.n_states,
            alpha=self.alpha,
            gamma=self.gamma,
            epsilon=self.epsilon,
            method=self.method,
            seed=seed,
            **self.decay_params(),
        )

    @classmethod
    def of(cls, learner: QLearner, kept: Learning) -> Learning:
        """The settings ``learner`` was made with; ``kept`` fills in an unused decay."""
        decaying = learner.epsilon_decay < 1.0
        return cls(
            alpha=learner.alpha,
            gamma=learner.gamma,
            epsilon=learner.initial_epsilon,
            method=learner.method,
            decay_epsilon=decaying,
            epsilon_decay=learner.epsilon_decay if decaying else kept.epsilon_decay,
            epsilon_min=learner.epsilon_min if decaying else kept.epsilon_min,
        )


#: The traits :func:`apply` hands to the engine.
APPLIED = (
    "alpha",
    "gamma",
    "epsilon",
    "decay_epsilon",
    "epsilon_decay",
    "epsilon_min",
    "slip",
    "pit_mode",
)


def apply(sim: Simulation, learning: Learning, name: str, value: object) -> None:
    """Hand the trait ``name``'s new ``value`` to ``sim``; what was learned is kept.

    ``learning`` holds every learning trait, ``value`` included. α and γ change only
    themselves; a new ε restarts ε's decay from it; turning decay off puts ε back to the
    slider's value; slip and pit mode replace the world with one under the new rule.
    """
    learner, world = sim.learner, sim.world
    if name in ("slip", "pit_mode"):
        rule = "slip" if name == "slip" else "pit"
        if getattr(world, rule) != value:
            sim.set_world(world.replace(**{rule: value}))
    elif name in ("alpha", "gamma"):
        if getattr(learner, name) != value:
            learner.set_params(**{name: value})
    elif name == "epsilon":
        if learner.initial_epsilon != value:
            learner.set_params(epsilon=value)
            learner.set_params(**learning.decay_params())
    elif name in ("decay_epsilon", "epsilon_decay", "epsilon_min"):
        if name == "decay_epsilon" and not value:
            learner.set_params(epsilon=learning.epsilon)  # decay off: ε is the slider's again
        learner.set_params(**learning.decay_params())
    else:
        raise ValueError(f"unknown parameter {name!r}; allowed: {', '.join(APPLIED)}")


def preset_names(widget: object) -> list[str]:
    """The presets ``widget`` offers: every one, and :data:`CUSTOM` with a world of its own."""
    custom = getattr(widget, "_custom_world", None) is not None
    return [*presets.names(), *([CUSTOM] if custom else [])]


def preset_of(world: GridWorld) -> str:
    """The preset ``world`` is an unedited copy of, or :data:`CUSTOM`."""
    if world.name in presets.names() and world == presets.load(world.name):
        return world.name
    return CUSTOM


def max_steps_of(preset: str) -> int:
    """The preset's step limit; a world of one's own gets the lesson grids' limit."""
    return presets.get("Simple" if preset == CUSTOM else preset).max_steps


def new_simulation(
    world: GridWorld, learning: Learning, seed: int | None, max_steps: int
) -> Simulation:
    """A fresh simulation: ``world`` and a new learner with ``learning``'s settings."""
    return Simulation(world, learning.learner(world, seed), max_steps=max_steps)


def preset_options(custom: GridWorld | None) -> list[tuple[str, str]]:
    """The environment dropdown's (label, name) pairs, with the custom world last if any."""
    options = []
    for name in presets.names():
        world = presets.load(name)
        options.append((f"{name} ({world.cols}×{world.rows})", name))
    if custom is not None:
        options.append((f"{CUSTOM} ({custom.cols}×{custom.rows})", CUSTOM))
    return options
