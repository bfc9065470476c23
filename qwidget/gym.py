"""A Gymnasium environment over any qwidget :class:`~qwidget.engine.world.GridWorld`.

Optional: it needs ``gymnasium`` (``pip install qwidget[gym]``). ``import qwidget`` never imports
this module, so the rest of the package works without it.

>>> import qwidget as qw
>>> from qwidget.gym import GridWorldEnv
>>> env = GridWorldEnv(qw.presets.load("CliffWalking"))
>>> env.reset(seed=0)
(36, {'prob': 1.0})

Importing it also registers the environments with Gymnasium: ``qwidget/GridWorld-v0`` takes
``world=`` or ``preset=`` (``gymnasium.make("qwidget/GridWorld-v0", preset="Maze")``), and every
preset has an id of its own with the preset's time limit, ``qwidget/<preset>-v0``
(``qwidget/Cliff-v0``, ``qwidget/FrozenLake8x8-v0``, ...; all in ``PRESET_IDS``). Gymnasium
imports the module named before a colon, so in a fresh interpreter
``gymnasium.make("qwidget.gym:qwidget/Cliff-v0")`` needs no import of its own.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as error:  # pragma: no cover - exercised by a test that hides gymnasium
    raise ImportError(
        "qwidget.gym needs the optional dependency gymnasium: pip install qwidget[gym]"
    ) from error

from .engine import presets
from .engine.world import Action, Cell, GridWorld
from .widget.scene import CELL_RGB

__all__ = ["GridWorldEnv", "CELL_PIXELS", "DEFAULT_PRESET", "ENV_ID", "PRESET_IDS"]

#: The id under which ``gymnasium.make(ENV_ID, world=...)`` (or ``preset=...``) builds a
#: ``GridWorldEnv``.
ENV_ID = "qwidget/GridWorld-v0"

#: The world of ``GridWorldEnv()`` and ``gymnasium.make(ENV_ID)`` when none is given.
DEFAULT_PRESET = "Simple"

#: Each preset's own id: ``gymnasium.make(PRESET_IDS["Cliff"])`` is ``qwidget/Cliff-v0``, an
#: episode truncated after the preset's ``max_steps`` by Gymnasium's ``TimeLimit``.
PRESET_IDS = {name: f"qwidget/{name}-v0" for name in presets.names()}

#: Side of one cell in ``render_mode="rgb_array"`` images.
CELL_PIXELS = 32

# The widget's colours (scene.py is pure numpy), so the picture looks like the widget's grid.
_PALETTE = np.array([CELL_RGB[Cell(kind)] for kind in range(len(Cell))], dtype=np.uint8)
_AGENT_RGB = np.array([0, 229, 255], dtype=np.uint8)
_GRID_LINE_RGB = np.array([18, 20, 27], dtype=np.uint8)


class GridWorldEnv(gym.Env):
    """A qwidget gridworld as a Gymnasium environment.

    ## Description
    The agent crosses a rectangular grid from its start cell to a goal. Cells are empty, the
    start, walls, pits or goals, exactly as in the ``GridWorld`` given; any qwidget preset works
    (``qw.presets.load("CliffWalking")``, ``"FrozenLake4x4"``, ...). On a slippery world a move
    goes to one of the two perpendicular directions with probability ``world.slip`` (half
    each); the slips are drawn from the environment's ``np_random``, so ``reset(seed=...)``
    makes a rollout repeatable.

    The whole model is available as ``P``, in the format of Gymnasium's toy-text environments:
    ``P[state][action]`` is the list ``world.outcomes(state, action)`` of
    ``(probability, next_state, reward, terminated)``.

    ## Action Space
    ``Discrete(4)``, in qwidget's order, which is **not** the order of Gymnasium's own
    CliffWalking or FrozenLake:

    - 0: up
    - 1: down
    - 2: left
    - 3: right

    ## Observation Space
    ``Discrete(rows * cols)``: the agent's cell as ``y * cols + x``, ``x`` the column from
    the left and ``y`` the row from the top.

    ## Starting State
    The world's single start cell.

    ## Reward
    Set by ``world.rewards``: ``step`` for moving into an empty or start cell, ``wall`` for
    bumping into a wall or the edge (the agent stays), ``pit`` for a pit and ``goal`` for a
    goal. The seed's defaults are -1, -5, -100 and +100. A cell in ``world.cell_rewards``
    pays its own reward instead (``world.cell_reward(x, y)``), in ``P`` as in ``step``.

    ## Episode End
    - Termination: the agent reaches a goal, or a pit when ``world.pit == "terminal"``. With
      ``pit="restart"`` a pit sends the agent back to the start and the episode goes on.
    - Truncation: after ``max_steps`` steps, when ``max_steps`` is given (or wrap the
      environment in ``gymnasium.wrappers.TimeLimit``).

    ``reset`` and ``step`` return the info ``{"prob": p}``, the probability of the outcome.

    ## Arguments
    - ``world``: the ``GridWorld`` to play in; or
    - ``preset``: the name of a qwidget preset (``"Cliff"``, ...). With neither, the
      ``"Simple"`` preset. The schedule of a changing world (``BlockingMaze``) is not followed:
      the environment plays its first world.
    - ``render_mode``: ``None``, ``"ansi"`` (the text map with the agent as ``A``) or
      ``"rgb_array"`` (an ``(rows * 32, cols * 32, 3)`` ``uint8`` picture in the widget's colours).
    - ``max_steps``: truncate episodes after this many steps; ``None`` never truncates. (The
      per-preset ids ``qwidget/<preset>-v0`` truncate at the preset's own ``max_steps``
      through Gymnasium's ``TimeLimit`` instead.)
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        world: GridWorld | None = None,
        render_mode: str | None = None,
        max_steps: int | None = None,
        *,
        preset: str | None = None,
    ) -> None:
        if world is not None and preset is not None:
            raise ValueError(
                f"give world= or preset=, not both (got world={world!r}, preset={preset!r})"
            )
        if world is None:
            world = presets.load(DEFAULT_PRESET if preset is None else preset)
        if not isinstance(world, GridWorld):
            raise ValueError(f"world must be a qwidget.GridWorld, got {world!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            modes = ", ".join(map(repr, self.metadata["render_modes"]))
            raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")
        if max_steps is not None and not (
            isinstance(max_steps, (int, np.integer))
            and not isinstance(max_steps, bool)
            and max_steps > 0
        ):
            raise ValueError(f"max_steps must be a positive integer or None, got {max_steps!r}")
        self.world = world
        self.render_mode = render_mode
        self.max_steps = None if max_steps is None else int(max_steps)
        self.observation_space = spaces.Discrete(world.n_states)
        self.action_space = spaces.Discrete(world.n_actions)
        self.P: dict[int, dict[int, list[tuple[float, int, float, bool]]]] = {
            state: {int(action): world.outcomes(state, action) for action in Action}
            for state in range(world.n_states)
        }
        self.s = world.start
        self.steps = 0
        self.lastaction: int | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, float]]:
        """Put the agent on the start; ``seed`` re-seeds the generator that draws slips."""
        super().reset(seed=seed)
        self.s = self.world.start
        self.steps = 0
        self.lastaction = None
        return int(self.s), {"prob": 1.0}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, float]]:
        """Move; returns ``(observation, reward, terminated, truncated, {"prob": p})``."""
        if not self.action_space.contains(action):
            raise ValueError(
                f"action must be 0 (up), 1 (down), 2 (left) or 3 (right), got {action!r}"
            )
        action = int(action)
        next_state, reward, terminated = self.world.step(self.s, action, self.np_random)
        probability = next(
            p
            for p, s2, r, done in self.P[self.s][action]
            if (s2, r, done) == (next_state, reward, terminated)
        )
        self.s = next_state
        self.lastaction = action
        self.steps += 1
        truncated = not terminated and self.max_steps is not None and self.steps >= self.max_steps
        return (
            int(next_state),
            float(reward),
            bool(terminated),
            bool(truncated),
            {"prob": float(probability)},
        )

    def render(self) -> str | np.ndarray | None:
        """The current state as text (``"ansi"``) or as an RGB picture (``"rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "GridWorldEnv.render() was called without a render_mode; pass "
                'render_mode="ansi" or "rgb_array" to GridWorldEnv(...)'
            )
            return None
        if self.render_mode == "ansi":
            return self._render_text()
        return self._render_rgb()

    def _render_text(self) -> str:
        lines = [list(line) for line in self.world.to_text().splitlines()]
        x, y = self.world.position(self.s)
        lines[y][x] = "A"
        return "\n".join("".join(line) for line in lines) + "\n"

    def _render_rgb(self) -> np.ndarray:
        size = CELL_PIXELS
        kinds = np.asarray(self.world.cells, dtype=np.intp)
        image = np.repeat(np.repeat(_PALETTE[kinds], size, axis=0), size, axis=1)
        image[::size, :] = _GRID_LINE_RGB
        image[:, ::size] = _GRID_LINE_RGB
        x, y = self.world.position(self.s)
        rows, cols = np.ogrid[:size, :size]
        centre = (size - 1) / 2
        disc = (rows - centre) ** 2 + (cols - centre) ** 2 <= (0.3 * size) ** 2
        image[y * size : (y + 1) * size, x * size : (x + 1) * size][disc] = _AGENT_RGB
        return image

    def close(self) -> None:
        """Nothing to release: rendering opens no window."""


def _register() -> None:
    """Register ``ENV_ID`` and one id per preset, each once (re-importing changes nothing)."""
    # A string entry point keeps the specs picklable, for Gymnasium's AsyncVectorEnv.
    entry_point = f"{__name__}:GridWorldEnv"
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=entry_point)
    for name, env_id in PRESET_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=entry_point,
                kwargs={"preset": name},
                max_episode_steps=presets.load(name).max_steps,
            )


_register()
