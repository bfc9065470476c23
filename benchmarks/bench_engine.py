"""The engine's fast paths against the loops a user would otherwise write.

Measured, each as a rate and as a ratio to a baseline timed in the same rounds:

- ``Simulation.train``: the widget's "Train N episodes" (1000 episodes of CliffWalking).
- ``Simulation.step()``: one step at a time with its full ``StepRecord``.
- ``Simulation.step()`` keeping the undo history of ``back`` (the default 1,000 steps)
  against ``undo_size=0``, which keeps none (at most 15 % slower), and ``train`` with and
  without it (``train`` keeps no history, so the two are the same).
- ``train_batch`` with 1000 runs, Q-learning and Sarsa, in agent-steps per second.
- Sutton & Barto's cliff experiment: 500 episodes × 100 runs, Sarsa and Q-learning.
- A step of Sarsa(λ) and of Dyna-Q (10 planning updates) on the Dyna maze, against a step of
  Q-learning there, and a step of Sarsa(λ) far into one long episode against its first steps
  (its traces are sparse, so a step costs the same however long the episode has run).

Run with ``python -m benchmarks.bench_engine`` (or everything with ``python -m benchmarks``).
"""

from __future__ import annotations

import time

import qwidget as qw
from qwidget.engine.simulation import UNDO_SIZE

from . import baselines, prototype_numba
from .harness import REPEATS, Row, cpu_seconds, header, median, paired_ratio, rate, rounds, table

ALPHA, GAMMA, EPSILON = baselines.ALPHA, baselines.GAMMA, baselines.EPSILON
TRAIN_EPISODES = 1000
STEP_COUNT = 20_000
BATCH_RUNS, BATCH_EPISODES = 1000, 100
EXPERIMENT_RUNS, EXPERIMENT_EPISODES = 100, 500
#: Sutton & Barto's settings for the Dyna maze (Figure 8.2), and the rules' own numbers.
MAZE_PARAMS = {"alpha": 0.1, "gamma": 0.95, "epsilon": 0.1}
MAZE_STEPS = 5_000
LAMBDA, PLANNING_STEPS = 0.9, 10
#: How far into one endless episode the late Sarsa(λ) steps are timed.
LONG_EPISODE = 20_000

TARGETS = {
    "train": 30.0,  # × the Gymnasium loop
    "step": 3.0,
    "batch": 150.0,
    "experiment": 2.0,  # seconds, both methods
}


def cliff_simulation(
    method: str = "q-learning", seed: int = 0, undo_size: int = UNDO_SIZE
) -> qw.Simulation:
    world = qw.presets.load("CliffWalking")
    learner = qw.QLearner(
        world.n_states, alpha=ALPHA, gamma=GAMMA, epsilon=EPSILON, method=method, seed=seed
    )
    return qw.Simulation(world, learner, max_steps=baselines.MAX_STEPS, undo_size=undo_size)


def train_steps(sim: qw.Simulation) -> int:
    sim.train(TRAIN_EPISODES)
    return sim.total_steps


def single_steps(sim: qw.Simulation) -> int:
    step = sim.step
    for _ in range(STEP_COUNT):
        step()
    return STEP_COUNT


def batch_steps(world: qw.GridWorld, method: str) -> int:
    result = qw.train_batch(
        world,
        runs=BATCH_RUNS,
        episodes=BATCH_EPISODES,
        method=method,
        alpha=ALPHA,
        gamma=GAMMA,
        epsilon=EPSILON,
        max_steps=baselines.MAX_STEPS,
        seed=0,
    )
    return int(result.episode_lengths.sum())


def gymnasium(min_steps: int, method: str = "q-learning") -> tuple:
    """The Gymnasium loop as a contender: the environment is made outside the timing."""
    return (
        baselines.make_cliff_env,
        lambda env: baselines.gymnasium_loop(min_steps, method, env=env),
    )


def sutton_barto_cliff() -> dict[str, float]:
    """Example 6.6: mean reward of the last 100 episodes, Sarsa and Q-learning."""
    world = qw.presets.load("CliffWalking")
    means = {}
    for method in ("sarsa", "q-learning"):
        result = qw.train_batch(
            world,
            runs=EXPERIMENT_RUNS,
            episodes=EXPERIMENT_EPISODES,
            method=method,
            alpha=ALPHA,
            gamma=GAMMA,
            epsilon=EPSILON,
            max_steps=100_000,  # no time limit in the book
            seed=0,
        )
        means[method] = float(result.mean_rewards()[-100:].mean())
    return means


def single_agent_rows() -> list[Row]:
    have_gym = baselines.gymnasium_available()
    contenders = {
        "plain": lambda: baselines.plain_python_loop(200_000),
        "train": (cliff_simulation, train_steps),
        "step": (cliff_simulation, single_steps),
    }
    if have_gym:
        contenders["gym"] = gymnasium(20_000)
    if prototype_numba.available():
        prototype_numba.check()  # compiles it outside the timing
        contenders["numba"] = (cliff_simulation, numba_train_steps)
    rates = rounds(contenders)
    gym_text = "gymnasium not installed"
    if have_gym:
        gym_text = f"gymnasium loop {rate(median(rates['gym']), 'steps')}"
    plain_text = f"plain-Python loop {rate(median(rates['plain']), 'steps')}"

    rows = []
    for key, label, target in (
        ("train", f"Simulation.train({TRAIN_EPISODES}), Q-learning", TARGETS["train"]),
        ("step", "Simulation.step() with full records", TARGETS["step"]),
        ("numba", f"prototype: numba train({TRAIN_EPISODES})", TARGETS["train"]),
    ):
        if key not in rates:
            continue
        ours = rate(median(rates[key]), "steps")
        if have_gym:
            ratio = paired_ratio(rates[key], rates["gym"])
            rows.append(
                Row(label, ours, gym_text, f"{ratio:.1f}×", f"≥ {target:g}×", ratio >= target)
            )
        else:
            rows.append(Row(label, ours, gym_text))
        ratio = paired_ratio(rates[key], rates["plain"])
        rows.append(Row("", "", plain_text, f"{ratio:.2f}×"))
    if not prototype_numba.available():
        rows.append(Row("prototype: numba train", "numba not installed"))
    return rows


def history_rows() -> list[Row]:
    """What ``Simulation.back``'s undo history costs ``step()``, and that ``train`` keeps none."""
    rates = rounds(
        {
            "kept": (cliff_simulation, single_steps),
            "none": (lambda: cliff_simulation(undo_size=0), single_steps),
            "train": (cliff_simulation, train_steps),
            "train-none": (lambda: cliff_simulation(undo_size=0), train_steps),
        }
    )
    ratio = paired_ratio(rates["kept"], rates["none"])
    without = f"undo_size=0 {rate(median(rates['none']), 'steps')}"
    trained = cliff_simulation()
    trained.train(10)
    train_ratio = paired_ratio(rates["train"], rates["train-none"])
    return [
        Row(
            f"Simulation.step(), undo history of {UNDO_SIZE:,} steps",
            rate(median(rates["kept"]), "steps"),
            without,
            f"{ratio:.2f}×",
            "≥ 0.87× (≤ 15 % slower)",
            ratio >= 1 / 1.15,
        ),
        Row(
            f"Simulation.train({TRAIN_EPISODES}), undo_size {UNDO_SIZE:,}",
            rate(median(rates["train"]), "steps"),
            f"undo_size=0 {rate(median(rates['train-none']), 'steps')}",
            f"{train_ratio:.2f}×",
        ),
        Row(
            "  steps back() can undo after train",
            f"{trained.undoable}",
            "",
            "",
            "0 (no history)",
            trained.undoable == 0,
        ),
    ]


def numba_train_steps(sim: qw.Simulation) -> int:
    prototype_numba.train_numba(sim, TRAIN_EPISODES)
    return sim.total_steps


def batch_rows() -> list[Row]:
    have_gym = baselines.gymnasium_available()
    world = qw.presets.load("CliffWalking")
    rows = []
    for method in ("q-learning", "sarsa"):
        contenders = {"batch": lambda method=method: batch_steps(world, method)}
        if have_gym:
            contenders["gym"] = gymnasium(20_000, method)
        if method == "q-learning":
            contenders["lockstep"] = lambda: baselines.numpy_lockstep(BATCH_RUNS, 200)
        if prototype_numba.available():
            contenders["numba"] = lambda method=method: prototype_numba.train_batch_numba(
                world, BATCH_RUNS, BATCH_EPISODES, method, alpha=ALPHA, gamma=GAMMA, epsilon=EPSILON
            )
        rates = rounds(contenders)
        target = TARGETS["batch"]
        for key, label in (
            ("batch", f"train_batch, {BATCH_RUNS} runs × {BATCH_EPISODES} ep, {method}"),
            ("numba", f"prototype: numba, {BATCH_RUNS} runs, {method}"),
        ):
            if key not in rates:
                continue
            ours = rate(median(rates[key]), "agent-steps")
            if have_gym:
                ratio = paired_ratio(rates[key], rates["gym"])
                gym_text = f"gymnasium {method} loop {rate(median(rates['gym']), 'steps')}"
                rows.append(
                    Row(label, ours, gym_text, f"{ratio:.0f}×", f"≥ {target:g}×", ratio >= target)
                )
            else:
                rows.append(Row(label, ours, "gymnasium not installed"))
            if key == "batch" and "lockstep" in rates:
                ratio = paired_ratio(rates["batch"], rates["lockstep"])
                lockstep = f"numpy lock-step {rate(median(rates['lockstep']), 'agent-steps')}"
                rows.append(Row("", "", lockstep, f"{ratio:.2f}×"))
    return rows


def experiment_rows() -> list[Row]:
    cpu, wall, means = [], [], None
    for _ in range(REPEATS):
        start = time.perf_counter()
        seconds, means = cpu_seconds(sutton_barto_cliff)
        wall.append(time.perf_counter() - start)
        cpu.append(seconds)
    bound = TARGETS["experiment"]
    label = f"S&B cliff: {EXPERIMENT_EPISODES} ep × {EXPERIMENT_RUNS} runs × 2 methods"
    return [
        Row(label, f"{median(cpu):.2f} s CPU", "", "", f"< {bound:g} s", median(cpu) < bound),
        Row("", f"{median(wall):.2f} s wall", "", "", "", None),
        Row(
            "  mean reward, last 100 episodes",
            f"Sarsa {means['sarsa']:.1f}, Q {means['q-learning']:.1f}",
            "book: Sarsa ≈ -25, Q-learning ≈ -50",
        ),
    ]


def maze_simulation(method: str = "q-learning", world: qw.GridWorld | None = None, **options):
    """A fresh learner on the Dyna maze (or ``world``), with the book's settings."""
    world = qw.presets.load("DynaMaze") if world is None else world
    learner = qw.QLearner(world.n_states, method=method, seed=0, **MAZE_PARAMS, **options)
    return qw.Simulation(world, learner)


def maze_steps(sim: qw.Simulation) -> int:
    step = sim.step
    for _ in range(MAZE_STEPS):
        step()
    return MAZE_STEPS


def endless_maze() -> qw.GridWorld:
    """The Dyna maze with its goal walled in: one episode that never ends."""
    return qw.presets.load("DynaMaze").with_cell(8, 1, "wall").replace(max_steps=10**9)


def late_lambda_simulation() -> qw.Simulation:
    """Sarsa(λ) ``LONG_EPISODE`` steps into one episode (prepared outside the timing)."""
    sim = maze_simulation("sarsa-lambda", endless_maze(), lam=LAMBDA)
    for _ in range(LONG_EPISODE):
        sim.step()
    return sim


def beyond_one_step_rows() -> list[Row]:
    rates = rounds(
        {
            "q": (maze_simulation, maze_steps),
            "lambda": (lambda: maze_simulation("sarsa-lambda", lam=LAMBDA), maze_steps),
            "dyna": (lambda: maze_simulation("dyna-q", planning_steps=PLANNING_STEPS), maze_steps),
            "early": (
                lambda: maze_simulation("sarsa-lambda", endless_maze(), lam=LAMBDA),
                maze_steps,
            ),
            "late": (late_lambda_simulation, maze_steps),
        }
    )
    q_text = f"Q-learning step() {rate(median(rates['q']), 'steps')}"
    rows = [
        Row(
            f"Simulation.step(), Q-learning, {MAZE_STEPS:,} steps",
            rate(median(rates["q"]), "steps"),
        )
    ]
    for key, label in (
        ("lambda", f"Simulation.step(), Sarsa(λ = {LAMBDA:g})"),
        ("dyna", f"Simulation.step(), Dyna-Q (n = {PLANNING_STEPS})"),
    ):
        ratio = paired_ratio(rates[key], rates["q"])
        rows.append(Row(label, rate(median(rates[key]), "steps"), q_text, f"{ratio:.2f}×"))
    ratio = paired_ratio(rates["late"], rates["early"])
    early = f"its first {MAZE_STEPS:,} steps {rate(median(rates['early']), 'steps')}"
    rows.append(
        Row(
            f"  Sarsa(λ), {LONG_EPISODE:,} steps into one episode",
            rate(median(rates["late"]), "steps"),
            early,
            f"{ratio:.2f}×",
            "≥ 0.8× (flat)",
            ratio >= 0.8,
        )
    )
    return rows


def run() -> None:
    """Print the engine tables (without the header)."""
    print("## engine: CliffWalking, α 0.5, γ 1, ε 0.1, time limit 1000 steps")
    if not baselines.gymnasium_available():
        print("gymnasium is not installed: its baseline is skipped (pip install gymnasium)")
    rows = single_agent_rows()
    rows += history_rows()
    rows += batch_rows()
    rows += experiment_rows()
    print(table(rows))
    print()
    print(
        f"## engine, beyond one step: DynaMaze, α {MAZE_PARAMS['alpha']:g}, "
        f"γ {MAZE_PARAMS['gamma']:g}, ε {MAZE_PARAMS['epsilon']:g}, from a fresh learner"
    )
    print(table(beyond_one_step_rows()))


def main() -> None:
    print(header("qwidget engine benchmark"))
    print()
    run()


if __name__ == "__main__":
    main()
