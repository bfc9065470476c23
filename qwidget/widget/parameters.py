"""The widget's parameters and the engine's objects, both ways; no widget library needed.

The traits of :class:`~qwidget.widget.app.QLearningWidget` describe a learner (α, γ, ε, the
method, ε decay) and the rules of a world (slip, what a pit does). This module builds a fresh
:class:`~qwidget.engine.simulation.Simulation` from them, reads them back from a given one,
and says which preset a world is an unedited copy of.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields

from ..engine import presets
from ..engine.agents import ALL_METHODS, RULE_PARAMETERS, QLearner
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
    "first_world",
    "for_preset",
    "renewed",
    "schedule_of",
    "preset_options",
]

#: The preset name of a world that is no unedited preset.
CUSTOM = "Custom"
#: The algorithm's names as the dropdown shows them, accepted for ``method`` too.
METHOD_LABELS = {label: key for key, label in ALL_METHODS.items()}


@dataclass(frozen=True)
class Learning:
    """What the widget's traits say about the learner (the fields are the traits' names).

    ``epsilon`` is the starting ε (the slider's); with ``decay_epsilon`` off,
    ``epsilon_decay`` and ``epsilon_min`` are kept for when it is turned on again, but do not
    apply. ``n_step``, ``lam``, ``planning_steps`` and ``kappa`` are handed to every learner
    and used only by the rules beyond one step that need them (``RULE_PARAMETERS``).
    """

    alpha: float
    gamma: float
    epsilon: float
    method: str
    decay_epsilon: bool
    epsilon_decay: float
    epsilon_min: float
    n_step: int = 4
    lam: float = 0.9
    planning_steps: int = 10
    kappa: float = 1e-4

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
            **self.rule_params(),
        )

    def rule_params(self) -> dict[str, float]:
        """``n_step``, ``lam``, ``planning_steps`` and ``kappa``, for any learner."""
        return {name: getattr(self, name) for name in RULE_PARAMETERS}

    @classmethod
    def of(cls, learner: QLearner, kept: Learning) -> Learning:
        """The settings ``learner`` was made with; ``kept`` fills in an unused decay and the
        parameters its rule does not use (a loaded Q-learner has no λ of its own)."""
        decaying = learner.epsilon_decay < 1.0
        rule = {
            name: getattr(learner if learner.method in methods else kept, name)
            for name, methods in RULE_PARAMETERS.items()
        }
        return cls(
            alpha=learner.alpha,
            gamma=learner.gamma,
            epsilon=learner.initial_epsilon,
            method=learner.method,
            decay_epsilon=decaying,
            epsilon_decay=learner.epsilon_decay if decaying else kept.epsilon_decay,
            epsilon_min=learner.epsilon_min if decaying else kept.epsilon_min,
            **rule,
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
    *RULE_PARAMETERS,
)


def apply(sim: Simulation, learning: Learning, name: str, value: object) -> None:
    """Hand the trait ``name``'s new ``value`` to ``sim``; what was learned is kept.

    ``learning`` holds every learning trait, ``value`` included. α and γ change only
    themselves; a new ε restarts ε's decay from it; turning decay off puts ε back to the
    slider's value; slip and pit mode replace the world with one under the new rule (and
    every world of a schedule);
    ``n_step``, ``lam``, ``planning_steps`` and ``kappa`` change the learner in place (a new n
    applies once no n-step update waits, from the next episode).
    """
    learner, world = sim.learner, sim.world
    if name in ("slip", "pit_mode"):
        rule = "slip" if name == "slip" else "pit"
        if getattr(world, rule) != value:
            sim.set_world(world.replace(**{rule: value}))
        if sim.schedule is not None and any(
            getattr(later, rule) != value for _, later in sim.schedule
        ):
            # The rule holds for the maps to come too: BlockingMaze's moved wall keeps the
            # slip a person chose, and so does Reset All's first map.
            sim.schedule = tuple(
                (steps, later.replace(**{rule: value})) for steps, later in sim.schedule
            )
    elif name in ("alpha", "gamma"):
        if getattr(learner, name) != value:
            learner.set_params(**{name: value})
    elif name == "epsilon":
        if learner.initial_epsilon != value:
            learner.set_params(epsilon=value)
            learner.set_params(**learning.decay_params())
    elif name in RULE_PARAMETERS:
        if getattr(learner, name) != value:
            learner.set_params(**{name: value})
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


def first_world(sim: Simulation) -> GridWorld:
    """The world that says which environment ``sim`` shows: its schedule's first world if
    the world changes (a BlockingMaze after its change is still the BlockingMaze), else its
    world."""
    return sim.world if sim.schedule is None else sim.schedule[0][1]


def max_steps_of(preset: str) -> int:
    """The preset's step limit; a world of one's own gets the lesson grids' limit."""
    return presets.get("Simple" if preset == CUSTOM else preset).max_steps


def new_simulation(
    world: GridWorld,
    learning: Learning,
    seed: int | None,
    max_steps: int,
    schedule: Sequence[tuple[int, GridWorld]] | None = None,
) -> Simulation:
    """A fresh simulation: ``world`` and a new learner with ``learning``'s settings; with a
    ``schedule`` (which starts with ``world``) the world changes at its step counts."""
    return Simulation(world, learning.learner(world, seed), max_steps=max_steps, schedule=schedule)


def for_preset(
    preset: str,
    learning: Learning,
    seed: int | None,
    max_steps: int | None = None,
    world: GridWorld | None = None,
) -> Simulation:
    """A fresh simulation of the environment ``preset``: its map (or ``world``, the map a
    custom environment holds), its step limit unless ``max_steps`` is given, and, for a
    preset whose map changes, its schedule (:func:`schedule_of`)."""
    world = presets.load(preset) if world is None else world
    limit = max_steps_of(preset) if max_steps is None else max_steps
    return new_simulation(world, learning, seed, limit, schedule_of(preset))


def renewed(sim: Simulation, learning: Learning, seed: int | None) -> Simulation:
    """A fresh simulation of ``sim``'s map, step limit and schedule (a scheduled world starts
    again from the schedule's first world), with a new learner of ``learning``'s settings."""
    return new_simulation(first_world(sim), learning, seed, sim.max_steps, sim.schedule)


def schedule_of(preset: str) -> list[tuple[int, GridWorld]] | None:
    """The schedule of a preset whose map changes (``BlockingMaze``, ``ShortcutMaze``), or
    None for one that stays as it is (and for :data:`CUSTOM`)."""
    if preset == CUSTOM:
        return None
    schedule = presets.schedule(preset)
    return schedule if len(schedule) > 1 else None


def preset_options(custom: GridWorld | None) -> list[tuple[str, str]]:
    """The environment dropdown's (label, name) pairs, with the custom world last if any."""
    options = []
    for name in presets.names():
        world = presets.load(name)
        options.append((f"{name} ({world.cols}×{world.rows})", name))
    if custom is not None:
        options.append((f"{CUSTOM} ({custom.cols}×{custom.rows})", CUSTOM))
    return options
