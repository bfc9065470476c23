"""Save and load a whole experiment as JSON: map, rules, parameters, Q, history, random state.

The format is plain JSON (no pickle), so a saved file can be read, diffed and shared. Floats are
written with Python's shortest round-tripping repr, so loading gives back exactly what was saved,
and a loaded simulation continues exactly as the saved one would have.

Files are written to a temporary name beside the target and renamed over it, so a save that
fails half-way leaves an older file intact.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import stat
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .agents import Choice, QLearner
from .simulation import Simulation
from .world import GridWorld, Rewards

__all__ = ["save", "load", "to_dict", "from_dict", "FORMAT", "VERSION"]

FORMAT = "qwidget-experiment"
VERSION = 1


def to_dict(sim: Simulation) -> dict:
    """Everything needed to rebuild ``sim``, as JSON-ready Python objects."""
    world, learner = sim.world, sim.learner
    return {
        "format": FORMAT,
        "version": VERSION,
        "world": {
            "map": world.to_text(),
            "rewards": world.rewards.as_dict(),
            "slip": world.slip,
            "pit": world.pit,
            "name": world.name,
        },
        "learner": {
            "method": learner.method,
            "alpha": learner.alpha,
            "gamma": learner.gamma,
            "epsilon": learner.epsilon,
            "initial_epsilon": learner.initial_epsilon,
            "epsilon_decay": learner.epsilon_decay,
            "epsilon_min": learner.epsilon_min,
            "alpha_exponent": learner.alpha_exponent,
            "seed": learner.seed,
            "episodes": learner.episodes,
            "q": learner.q.tolist(),
            "q_a": None if learner.q_a is None else learner.q_a.tolist(),
            "q_b": None if learner.q_b is None else learner.q_b.tolist(),
            "visits": learner.visits.tolist(),
            "random": learner.rng.get_state(),
        },
        "simulation": {
            "max_steps": sim.max_steps,
            "seed": sim.seed,
            "log_size": sim.log_size,
            "history_size": sim.history_size,
            "state": sim.state,
            "episode": sim.episode,
            "step_in_episode": sim.step_in_episode,
            "total_steps": sim.total_steps,
            "episode_reward": sim.episode_reward,
            "trail": list(sim.trail),
            "last_trail": list(sim.last_trail),
            "pending_choice": None if sim._pending is None else asdict(sim._pending),
            "episode_rewards": sim.episode_rewards.tolist(),
            "episode_lengths": sim.episode_lengths.tolist(),
            "random": sim.rng.get_state(),
        },
    }


def save(sim: Simulation, path: str | os.PathLike) -> None:
    """Write ``sim`` to ``path`` as JSON, atomically.

    Raises
    ------
    OSError
        If the file cannot be written; an existing file at ``path`` is then left as it was.
    """
    text = json.dumps(to_dict(sim), allow_nan=False, indent=1)
    # Through a symbolic link to the file it names, so the link is kept, not replaced.
    target = Path(os.path.realpath(path))
    handle, temporary = _new_file_beside(target)
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as file:
            file.write(text)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _new_file_beside(target: Path) -> tuple[int, Path]:
    """Create an empty temporary file next to ``target``; return its descriptor and path.

    Not ``tempfile.mkstemp``: its files are private (mode 0600), and renaming one over a
    saved experiment would quietly take away everyone else's right to read it. This one
    gets the permissions of the file it will replace, or those of any new file.
    """
    for _ in range(100):
        temporary = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
        try:
            handle = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        try:
            if target.exists():
                os.chmod(temporary, stat.S_IMODE(target.stat().st_mode))
        except BaseException:
            os.close(handle)
            temporary.unlink(missing_ok=True)
            raise
        return handle, temporary
    raise FileExistsError(f"could not create a temporary file beside {target}")


def load(path: str | os.PathLike) -> Simulation:
    """Read a simulation written by :func:`save`.

    Raises
    ------
    ValueError
        If the file is not valid JSON, not a qwidget experiment, from a newer version, or its
        parts do not fit together (shapes, ranges, non-finite numbers).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a qwidget experiment: it is not UTF-8 text") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not a qwidget experiment: corrupt JSON ({error})") from None
    except RecursionError:
        raise ValueError(f"{path} is not a qwidget experiment: JSON nested too deeply") from None
    except ValueError as error:  # NaN or Infinity (save never writes them), a huge integer
        raise ValueError(f"{path}: {error}") from None
    try:
        return from_dict(data)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def _reject_constant(name: str):
    raise ValueError(f"non-finite number {name} in saved file")


def from_dict(data: dict) -> Simulation:
    """Rebuild a simulation from :func:`to_dict`'s output, checking every part.

    Raises
    ------
    ValueError
        If anything is missing, of the wrong shape or out of range.
    """
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"not a qwidget experiment (no 'format': {FORMAT!r})")
    version = data.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ValueError(f"unknown experiment version {version!r}")
    if version > VERSION:
        raise ValueError(
            f"saved by a newer qwidget (format version {version}); this one reads up to "
            f"{VERSION}: upgrade qwidget to load it"
        )
    try:
        return _build(data)
    except (KeyError, TypeError, IndexError, AttributeError, OverflowError) as error:
        raise ValueError(f"incomplete or malformed experiment: {error!r}") from None


def _build(data: dict) -> Simulation:
    w, lrn, s = data["world"], data["learner"], data["simulation"]
    if not (w["name"] is None or isinstance(w["name"], str)):
        raise ValueError(f"the world's name must be a string or null, got {w['name']!r}")
    world = GridWorld.from_text(
        w["map"], rewards=Rewards(**w["rewards"]), slip=w["slip"], pit=w["pit"], name=w["name"]
    )
    learner = QLearner(
        world.n_states,
        alpha=lrn["alpha"],
        gamma=lrn["gamma"],
        epsilon=lrn["initial_epsilon"],
        epsilon_decay=lrn["epsilon_decay"],
        epsilon_min=lrn["epsilon_min"],
        method=lrn["method"],
        seed=lrn["seed"],
        alpha_exponent=lrn["alpha_exponent"],
    )
    learner.set_params(epsilon=lrn["epsilon"])
    learner.initial_epsilon = float(lrn["initial_epsilon"])
    learner.episodes = _count("learner.episodes", lrn["episodes"])
    shape = (world.n_states, world.n_actions)
    learner.q[:] = _table("q", lrn["q"], shape)
    if learner.method == "double-q":
        learner.q_a[:] = _table("q_a", lrn["q_a"], shape)
        learner.q_b[:] = _table("q_b", lrn["q_b"], shape)
        # Double Q-learning acts on the mean of its two tables; every update keeps it so.
        if not np.array_equal(learner.q, 0.5 * (learner.q_a + learner.q_b)):
            raise ValueError("q must be the mean of q_a and q_b for double-q")
    visits = _table("visits", lrn["visits"], shape)
    if np.any(visits < 0) or np.any(visits != np.round(visits)) or np.any(visits > 2**53):
        raise ValueError("visits must be non-negative whole numbers")
    learner.visits[:] = visits.astype(np.int64)
    learner.rng.set_state(lrn["random"])
    closed = world.terminal | world.wall | world.pits
    for name in ("q", "q_a", "q_b"):
        table = getattr(learner, name)
        if table is not None and np.any(table[closed] != 0.0):
            state = int(np.flatnonzero(closed & (table != 0.0).any(axis=1))[0])
            raise ValueError(
                "Q of terminal and wall states must be 0, and of pits (the agent never stands "
                f"on one): {name}[{state}] is {table[state].tolist()}"
            )

    sim = Simulation(
        world,
        learner,
        max_steps=s["max_steps"],
        seed=s["seed"],
        log_size=s["log_size"],
        history_size=s["history_size"],
    )
    state = s["state"]
    if not (_is_int(state) and 0 <= state < world.n_states and world.is_open(state)):
        raise ValueError(f"the agent's state {state!r} is not an open cell of the map")
    longest = sim.max_steps + 1  # an episode's trail: the start and one state per step
    trail = [_state(world, t) for t in _list("trail", s["trail"], longest)]
    last_trail = [_state(world, t) for t in _list("last_trail", s["last_trail"], longest)]
    if trail and (trail[-1] != state or not all(world.is_open(t) for t in trail)):
        raise ValueError("the trail must run through open cells and end at the agent's state")
    rewards = [_finite("episode_rewards", r) for r in s["episode_rewards"]]
    lengths = [_count("episode_lengths", n) for n in s["episode_lengths"]]
    if len(rewards) != len(lengths):
        raise ValueError(
            f"episode_rewards has {len(rewards)} entries but episode_lengths has {len(lengths)}"
        )
    if not all(1 <= n <= sim.max_steps for n in lengths):
        raise ValueError(f"episode_lengths must be in 1..max_steps ({sim.max_steps})")
    episode = _count("episode", s["episode"])
    if len(rewards) > min(episode, sim.history_size):
        raise ValueError(f"{len(rewards)} episodes of history but only {episode} finished")
    step_in_episode = _count("step_in_episode", s["step_in_episode"])
    if step_in_episode >= sim.max_steps:
        raise ValueError(
            f"step_in_episode {step_in_episode} must be below max_steps ({sim.max_steps}): "
            "an episode that long has already ended"
        )
    if len(trail) > step_in_episode + 1:
        raise ValueError(
            f"the trail has {len(trail)} states but the episode has taken only "
            f"{step_in_episode} steps"
        )
    total_steps = _count("total_steps", s["total_steps"])
    if total_steps < sum(lengths) + step_in_episode:
        raise ValueError(
            f"total_steps {total_steps} is less than the steps of the saved episodes and the "
            f"current one ({sum(lengths) + step_in_episode})"
        )
    sim.state = state
    sim.episode = episode
    sim.step_in_episode = step_in_episode
    sim.total_steps = total_steps
    sim.episode_reward = _finite("episode_reward", s["episode_reward"])
    sim.trail, sim.last_trail = trail or [state], last_trail
    sim._rewards.extend(rewards)
    sim._lengths.extend(lengths)
    sim.rng.set_state(s["random"])
    pending = s["pending_choice"]
    if pending is not None:
        # Sarsa's next action, chosen before the save and still to be taken.
        pending = Choice(**pending | {k: tuple(pending[k]) for k in ("q_values", "greedy")})
        if pending.state != state or learner.method != "sarsa":
            raise ValueError("the saved pending choice does not belong to the agent's state")
        learner._check_action(pending.action)
        _check_choice(pending, learner.n_actions)
        sim._pending = pending
    return sim


def _table(name: str, rows, shape: tuple[int, int]) -> np.ndarray:
    wanted = f"{name} must be a {shape[0]} x {shape[1]} table of numbers"
    if not (isinstance(rows, list) and all(isinstance(row, list) for row in rows)):
        raise ValueError(wanted)
    for i, row in enumerate(rows):
        for j, value in enumerate(row):
            # numpy would read "0.5" and true as numbers: a hand edit gone wrong, not a Q value.
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(
                    f"{name} holds non-finite or non-numeric entries: {name}[{i}][{j}] is {value!r}"
                )
    try:
        table = np.asarray(rows, dtype=float)
    except (TypeError, ValueError, OverflowError):
        # Ragged rows or huge integers; numpy's own message does not say which table.
        raise ValueError(wanted) from None
    if table.shape != shape:
        raise ValueError(f"{name} has shape {table.shape}, the map needs {shape}")
    if not np.all(np.isfinite(table)):
        raise ValueError(f"{name} holds non-finite numbers")
    return table


def _check_choice(choice: Choice, n_actions: int) -> None:
    numbers = (choice.roll, choice.epsilon, *choice.q_values)
    if (
        not isinstance(choice.explored, bool)
        or not all(_is_number(v) and math.isfinite(v) for v in numbers)
        or not (0.0 <= choice.roll < 1.0 and 0.0 <= choice.epsilon <= 1.0)
        or len(choice.q_values) != n_actions
        or not choice.greedy
        or not all(_is_int(a) and 0 <= a < n_actions for a in choice.greedy)
    ):
        raise ValueError(f"the saved pending choice is malformed: {choice!r}")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _list(name: str, value, longest: int) -> list:
    if not isinstance(value, list) or len(value) > longest:
        raise ValueError(f"{name} must be a list of at most {longest} states")
    return value


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _count(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    return value


def _state(world: GridWorld, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < world.n_states:
        raise ValueError(f"trail state {value!r} is not in 0..{world.n_states - 1}")
    return value
