"""One agent learning in one world: the loop of observe, choose, act, learn.

:class:`Simulation` owns the agent's position and the episode bookkeeping; the learner owns Q.
``step()`` returns a :class:`StepRecord` with everything the widget's panels show. ``train()``
runs whole episodes on a fast path with the same rules and the same random draws.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import checks, experiment
from .agents import METHODS, Choice, Planning, QLearner, Update, make_record
from .fast import run_episodes
from .planning import bellman_backup
from .randomness import UniformStream, standard_normal
from .state import SimulationState
from .world import DEFAULT_MAX_STEPS, DIRECTIONS, Action, Cell, GridWorld, parse_action

__all__ = ["Simulation", "StepRecord", "Sweep", "SWEEPS"]

#: Finished episodes that ``average_reward()`` averages over unless told otherwise.
AVERAGE_WINDOW = 100
#: Steps ``Simulation.back`` can undo unless told otherwise.
UNDO_SIZE = 1000


@dataclass(frozen=True)
class StepRecord:
    """One step of the agent-environment loop.

    Attributes
    ----------
    episode : int
        The episode the step belongs to, counted from 0.
    step : int
        The step's number within its episode, counted from 1.
    state, next_state : int
        Where the agent was and where the move left it.
    position, next_position : tuple of int
        The same as ``(x, y)``.
    choice : Choice
        How the action was chosen.
    reward : float
        What the environment returned.
    terminated : bool
        The move reached a terminal cell.
    truncated : bool
        The episode hit ``max_steps`` without terminating.
    update : Update
        The Q update the step caused.
    episode_reward : float
        The episode's total reward including this step.
    outcome : int
        Which outcome of the move happened: 0 the intended one, 1 and 2 the two
        perpendicular slips (see ``moved`` and ``slipped``).
    previous_update : Update or None
        After a person's move under a Sarsa rule, the update of the previous move, made in
        this step once its a' (this step's action) was known; None otherwise.
    more_updates : tuple of Update
        The further updates this step's move caused, after ``update``: n-step Sarsa's
        shortened returns of the moves still waiting when the episode ends. Empty otherwise.
    world_changed : bool
        The schedule switched the world after this step (``total_steps`` reached a step
        count of ``Simulation.schedule``): the next step is on the new map. The step itself
        happened on the old one; if the agent's cell closed it is now back on the start.

    ``update`` is None when this step was a person's move under a Sarsa rule that is still
    waiting for the next action, and under n-step Sarsa while fewer than n moves wait.
    """

    episode: int
    step: int
    state: int
    position: tuple[int, int]
    choice: Choice
    next_state: int
    next_position: tuple[int, int]
    reward: float
    terminated: bool
    truncated: bool
    update: Update | None
    episode_reward: float
    outcome: int = 0
    previous_update: Update | None = None
    # Left at their defaults by most steps (``make_record`` then reads them from the class).
    more_updates: tuple[Update, ...] = ()
    world_changed: bool = False

    @property
    def updates(self) -> tuple[Update, ...]:
        """Every update this step made, in the order made: ``previous_update``, ``update``,
        then ``more_updates`` (those that are there)."""
        made = tuple(u for u in (self.previous_update, self.update) if u is not None)
        return made + self.more_updates

    @property
    def planning(self) -> Planning | None:
        """Dyna's planning after this step's update (``update.planning``), or None."""
        return None if self.update is None else self.update.planning

    @property
    def moved(self) -> int:
        """The direction the agent actually moved (an ``Action``): the action chosen, or the
        perpendicular direction the ice sent it in (a bump into a wall counts as moving
        that way)."""
        return DIRECTIONS[self.choice.action][self.outcome]

    @property
    def slipped(self) -> bool:
        """Whether the move went another way than the action chosen."""
        return self.outcome != 0

    @property
    def action(self) -> int:
        """The action taken."""
        return self.choice.action

    @property
    def done(self) -> bool:
        """Whether this step ended its episode."""
        return self.terminated or self.truncated

    def describe(self) -> str:
        """The step as a short log line."""
        how = (
            "your move" if self.choice.manual else "explore" if self.choice.explored else "exploit"
        )
        end = " · goal!" if self.terminated and self.reward > 0 else ""
        end = " · terminal" if self.terminated and not end else end
        end = " · time limit" if self.truncated else end
        end += " · the map changes" if self.world_changed else ""
        slipped = f", slipped {Action(self.moved).name}" if self.slipped else ""
        return (
            f"ep {self.episode} step {self.step}: {self.position} {Action(self.action).name}"
            f"{slipped} → {self.next_position}  R={self.reward:g}  ({how}){end}"
        )


@dataclass(frozen=True)
class Sweep:
    """One synchronous Bellman backup of the learner's Q over every open state.

    Attributes
    ----------
    kind : str
        ``"optimality"`` (``R + γ max Q(s', ·)``) or ``"evaluation"`` (the Bellman expectation
        backup of a given policy).
    gamma : float
        The discount used.
    largest_change : float
        The largest ``|new Q - old Q|`` over every state and action (0 once converged).
    state, action : int
        Where that largest change happened (the first such pair).
    old_q, new_q : float
        Q(state, action) before and after.
    """

    kind: str
    gamma: float
    largest_change: float
    state: int
    action: int
    old_q: float
    new_q: float

    def describe(self) -> str:
        """The sweep as a short log line."""
        name = "Bellman optimality" if self.kind == "optimality" else "policy evaluation"
        return (
            f"{name} sweep (γ {self.gamma:g}): largest change {self.largest_change:.3g} "
            f"at {self.state} {Action(self.action).name} ({self.old_q:.3f} → {self.new_q:.3f})"
        )


#: The kinds of sweep ``Simulation.sweep`` makes.
SWEEPS = ("optimality", "evaluation")


class Simulation:
    """An agent, its learner and a world, stepped one move at a time.

    Parameters
    ----------
    world : GridWorld
        Where the agent lives.
    learner : QLearner, optional
        Its Q table and update rule; a default ``QLearner`` (α 0.1, γ 0.9, ε 0.3) if omitted,
        with the world's suggested γ (``world.gamma``) if it has one.
    max_steps : int, optional
        Steps after which an episode is truncated; the world's suggestion
        (``world.max_steps``) if omitted, or 100 if it has none.
    seed : int, optional
        Seeds the generator that draws slips, and through it the one that draws the rewards'
        noise (``Rewards.noise``). Defaults to one derived from the learner's seed, so a
        seeded learner alone makes the whole run reproducible.
    log_size : int
        How many recent steps ``log`` keeps.
    history_size : int
        How many finished episodes ``episode_rewards`` and ``episode_lengths`` keep; older ones
        are dropped so memory stays flat in long runs. ``episode`` still counts them all.
    undo_size : int
        How many of the latest steps :meth:`back` can undo (0 keeps none). Each kept step
        holds its ``StepRecord`` (about 40 numbers) and a few references, never a copy of the
        Q table: 1,000 steps keep about 50,000 numbers. The rules beyond one step add what
        their records and undo data hold: n-step Sarsa about 20 numbers per update and the
        n moves of its buffer (3 numbers each), Sarsa(λ) 2 numbers per pair with a trace
        (the pair and its old Q), Dyna 3 numbers per planning update (the pair and its old
        Q). With Dyna-Q's 50 planning steps, 1,000 steps keep about 200,000 numbers.
    schedule : sequence of (int, GridWorld), optional
        A world that changes: ``[(0, world), (1000, later_world), ...]``, as
        ``qw.presets.schedule(name)`` gives, in increasing step counts from 0 with ``world``
        first. When ``total_steps`` reaches a step count, the world switches after that step
        as after a map edit (:meth:`set_world`: Q and Dyna's model are kept); the switch is a
        barrier for :meth:`back`, :meth:`reset_all` goes back to the first world, and saving
        keeps the schedule.

    Attributes
    ----------
    state : int
        The agent's current state.
    episode : int
        Finished episodes; also the number of the current one, counted from 0.
    step_in_episode : int
        Steps taken in the current episode.
    total_steps : int
        Steps taken since the last ``reset_all``.
    episode_reward : float
        The current episode's reward so far.
    trail : list of int
        States visited in the current episode, the start first.
    last_trail : list of int
        The trail of the episode that finished last.
    log : collections.deque of StepRecord and Sweep
        The most recent steps and sweeps, newest last.
    last : StepRecord, Sweep or None
        The latest of them (``log[-1]``).
    schedule : tuple of (int, GridWorld) or None
        The worlds and when each takes over, if the world changes.
    """

    def __init__(
        self,
        world: GridWorld,
        learner: QLearner | None = None,
        max_steps: int | None = None,
        seed: int | None = None,
        log_size: int = 50,
        history_size: int = 10_000,
        undo_size: int = UNDO_SIZE,
        schedule=None,
    ) -> None:
        if not isinstance(world, GridWorld):
            raise ValueError(f"world must be a qwidget.GridWorld, got {world!r}")
        self.schedule = _check_schedule(schedule, world)
        if learner is None:
            suggested = {} if world.gamma is None else {"gamma": world.gamma}
            learner = QLearner(world.n_states, **suggested)
        if not isinstance(learner, QLearner):
            raise ValueError(f"learner must be a qwidget.QLearner, got {learner!r}")
        if learner.n_states != world.n_states or learner.n_actions != world.n_actions:
            raise ValueError(
                f"the learner has {learner.n_states} states × {learner.n_actions} actions but the "
                f"world has {world.n_states} × {world.n_actions}"
            )
        if max_steps is None:
            max_steps = world.max_steps or DEFAULT_MAX_STEPS
        self.max_steps = checks.positive_int("max_steps", max_steps)
        self.log_size = checks.positive_int("log_size", log_size)
        self.history_size = checks.positive_int("history_size", history_size)
        self.undo_size = checks.non_negative_int("undo_size", undo_size)
        seed = checks.seed(seed)
        self.world = world
        self.learner = learner
        self.seed = seed if seed is not None else _derived_seed(learner.seed)
        self._given: Choice | None = None  # a person's choice for the next step (``move``)
        self._reset_counters()

    def config(self) -> dict:
        """The arguments, besides the world and the learner, this simulation was made with
        (``schedule`` only if it has one)."""
        config = {
            "max_steps": self.max_steps,
            "seed": self.seed,
            "log_size": self.log_size,
            "history_size": self.history_size,
            "undo_size": self.undo_size,
        }
        if self.schedule is not None:
            config["schedule"] = self.schedule
        return config

    # -- resets ---------------------------------------------------------------------------

    def _reset_counters(self) -> None:
        self.rng = UniformStream(self.seed)
        self.noise_rng = UniformStream(_derived_seed(self.seed))
        self._follow_rules()
        self.episode = 0
        self.total_steps = 0
        self._rewards: deque[float] = deque(maxlen=self.history_size)
        self._lengths: deque[int] = deque(maxlen=self.history_size)
        self.log: deque[StepRecord] = deque(maxlen=self.log_size)
        self.last: StepRecord | None = None
        self.last_trail: list[int] = []
        self._start_episode()
        self._undo: deque[tuple] = deque(maxlen=self.undo_size)
        self._follow_schedule()

    def _follow_rules(self) -> None:
        """Read from the world what every step checks: the rewards' noise, and whether a move
        is a plain table lookup (no slip to draw, no noise to add)."""
        self._noise = self.world.rewards.noise
        self._plain = self.world.slip == 0.0 and not self._noise

    def _follow_schedule(self) -> None:
        """Find the next change of the schedule from ``total_steps``."""
        # ``_switch_at`` is the total step count at which the world changes next, -1 for
        # never: step() compares it with total_steps after every step.
        self._next_change, self._switch_at = 0, -1
        if self.schedule is None:
            return
        for index, (steps, _) in enumerate(self.schedule):
            if steps > self.total_steps:
                self._next_change, self._switch_at = index, steps
                return
        self._next_change = len(self.schedule)

    @property
    def next_change(self) -> tuple[int, GridWorld] | None:
        """``(total steps, world)`` of the schedule's next switch, or None if there is none."""
        if self._switch_at < 0:
            return None
        return self.schedule[self._next_change]

    def _start_episode(self) -> None:
        self.state = self.world.start
        self.step_in_episode = 0
        self.episode_reward = 0.0
        self.trail = [self.state]
        # A Sarsa rule picks a' before learning from (s, a); that pick is the next step's
        # action.
        self._pending: Choice | None = None
        # After a person's move, a Sarsa rule's update of (s, a, r, s') waits for their next a'.
        self._waiting: tuple | None = None
        # Traces and waiting n-step moves belong to one episode.
        if not self.learner._one_step:
            self.learner._new_episode()

    def reset_agent(self) -> None:
        """Put the agent back on the start; Q, ε and the episode count are kept.

        The interrupted episode is dropped, not counted as finished. Like a map edit, this
        is a barrier for :meth:`back`: the steps before it can no longer be undone.
        """
        self._start_episode()
        self._undo.clear()

    def reset_all(self) -> None:
        """Forget everything: Q, visit counts, ε, traces, Dyna's model, counters, history and
        generators; a scheduled world goes back to the schedule's first world."""
        self.learner.reset()
        if self.schedule is not None:
            self.world = self.schedule[0][1]
        self._reset_counters()

    def set_world(self, world: GridWorld) -> None:
        """Swap in an edited world of the same size, keeping what was learned.

        If the agent stands on a cell that is no longer open (it became a wall or a pit) it
        goes back to the start. Q rows of cells the agent can no longer stand on (terminal
        cells, walls and pits, which in ``"restart"`` mode send it back to the start) are
        zeroed: terminal states keep Q = 0, and a stale row would skew what the widget shows.
        The learner's traces and waiting n-step moves are dropped (they describe moves on
        the old map); Dyna's model keeps what it learned, but for the pairs of cells that are
        no longer open. A map edit on a scheduled world lasts until the next switch.

        Raises
        ------
        ValueError
            If the new world has another size.
        """
        if not isinstance(world, GridWorld):
            raise ValueError(f"world must be a qwidget.GridWorld, got {world!r}")
        if (world.rows, world.cols) != (self.world.rows, self.world.cols):
            raise ValueError(
                f"the new world is {world.cols}x{world.rows} but this simulation's is "
                f"{self.world.cols}x{self.world.rows}; make a new Simulation instead"
            )
        self._undo.clear()  # the undo records describe moves in the old world
        self.world = world
        self._follow_rules()
        closed = ~world.open_states
        for table in (self.learner.q, self.learner.q_a, self.learner.q_b):
            if table is not None:
                table[closed] = 0.0
        self.learner._map_changed(world.open_states)
        if not world.open_states[self.state]:
            self._start_episode()
        else:
            self.trail = [s for s in self.trail if world.open_states[s]] or [self.state]
            self._pending = self._waiting = None

    def toggle_cell(self, x: int, y: int, kind: Cell | str) -> Cell:
        """Edit the map as the widget's tools do: ``(x, y)`` becomes ``kind``, or empty if it
        already is ``kind``; what was learned is kept (see :meth:`set_world`).

        Returns
        -------
        Cell
            The cell's new kind.

        Raises
        ------
        ValueError
            For an edit the map rules forbid (see :meth:`GridWorld.with_cell`), with a
            message meant for the student; nothing changes then.
        """
        world = self.world.toggled(x, y, kind)
        if world is not self.world:
            self.set_world(world)
        return world.cell(x, y)

    # -- stepping -------------------------------------------------------------------------

    def step(self) -> StepRecord:
        """Take one step: choose, move, learn; start a new episode if this one ended."""
        learner, world = self.learner, self.world
        state = self.state
        keep = self._undo.maxlen > 0
        if keep:
            # What this step changes that its record cannot give back: a Sarsa rule's pending
            # choice and waiting update, the running total, a log entry that falls off the
            # end. References only, never a copy of the Q table; the random streams are wound
            # back by counting from the records how many numbers each step drew.
            log = self.log
            pending, waiting, total = self._pending, self._waiting, self.episode_reward
            dropped = log[0] if len(log) == log.maxlen else None
        # The unchecked ``_choose``, ``_draw`` and ``_update``: the states and actions passed
        # between the world and the learner are valid, and checking them again would cost
        # more than the step itself. ``move`` hands in a person's choice as ``_given``.
        given = self._given
        if given is not None:
            choice = given
        else:
            choice = self._pending if self._pending is not None else learner._choose(state)
        self._pending = None
        action = choice.action
        # ``learned``: for the rules beyond one step, each learning call's updates and undo
        # data, in order (None for the one-step rules, whose records say all).
        previous_update = learned = None
        if self._waiting is not None:  # a Sarsa update that waited for this a'
            if learner._one_step:
                previous_update = learner._update(*self._waiting, False, action)
            else:
                learned = [learner._learn(*self._waiting, False, False, action)]
                made = learned[0][0]
                previous_update = made[0] if made else None
            self._waiting = None
        if self._plain:  # one check for the common case
            outcome = 0
            next_state, reward, terminated = world.transitions[state][action][0]
        else:
            outcome = 0 if world.slip == 0.0 else world._draw(state, action, self.rng)
            next_state, reward, terminated = world.transitions[state][action][outcome]
            if self._noise:
                reward = reward + self._noise * standard_normal(self.noise_rng.random())
        steps = self.step_in_episode = self.step_in_episode + 1
        total_steps = self.total_steps = self.total_steps + 1
        episode_reward = self.episode_reward = self.episode_reward + reward
        truncated = not terminated and steps >= self.max_steps

        next_action = upcoming = update = more = None
        if learner.chooses_next and not terminated:
            if given is not None and not truncated:
                self._waiting = (state, action, reward, next_state)
            else:
                upcoming = learner._choose(next_state)
                next_action = upcoming.action
                if not truncated:
                    self._pending = upcoming
        if self._waiting is None:
            if learner._one_step:
                update = learner._update(state, action, reward, next_state, terminated, next_action)
            else:
                ends = terminated or truncated
                made = learner._learn(
                    state, action, reward, next_state, terminated, ends, next_action
                )
                learned = [made] if learned is None else [*learned, made]
                if made[0]:
                    update = made[0][0]
                    if len(made[0]) > 1:
                        more = made[0][1:]

        positions = world.positions
        record = make_record(
            StepRecord,
            {
                "episode": self.episode,
                "step": steps,
                "state": state,
                "position": positions[state],
                "choice": choice,
                "next_state": next_state,
                "next_position": positions[next_state],
                "reward": reward,
                "terminated": terminated,
                "truncated": truncated,
                "update": update,
                "episode_reward": episode_reward,
                "outcome": outcome,
            },
        )
        # Else their defaults: every entry costs the step time.
        if previous_update is not None:
            record.__dict__["previous_update"] = previous_update
        if more is not None:
            record.__dict__["more_updates"] = more
        self.log.append(record)
        self.last = record
        self.state = next_state
        self.trail.append(next_state)
        ending = None
        if terminated or truncated:
            if keep:
                ending = self._ending()
            self._finish_episode(decay=given is None)
        if keep:
            self._undo.append((record, ending, upcoming, pending, waiting, total, dropped, learned))
        if total_steps == self._switch_at:  # the schedule's next world takes over
            record.__dict__["world_changed"] = True  # nobody has seen the record yet
            self._switch_world()
        return record

    def _switch_world(self) -> None:
        """The schedule's next world takes over, as after a map edit (a barrier for back)."""
        _, world = self.schedule[self._next_change]
        self.set_world(world)
        self._follow_schedule()

    def move(self, action: int | str) -> StepRecord:
        """Take one step with the action a person chose instead of the learner's ε-greedy one.

        The world answers as usual (slips included) and the learner learns from the move by
        its own rule, so Q-learning still bootstraps from max Q(s', ·) whatever the move was:
        off-policy learning, watched. No random number is drawn for the choice, and ε does not
        decay at the end of an episode a move finished. The Sarsa rules need the next action
        a' to learn from a move, so their update waits for the next move (or step), which
        applies it first (``StepRecord.previous_update``); a move into a terminal cell learns
        at once.

        Parameters
        ----------
        action : Action, int or str
            ``qw.Action.RIGHT``, ``3`` or ``"RIGHT"`` (case ignored).

        Raises
        ------
        ValueError
            If ``action`` names no action; the message lists them. Nothing changes then.
        """
        self._given = self.learner.manual_choice(self.state, parse_action(action))
        try:
            return self.step()
        finally:
            self._given = None

    def _ending(self) -> tuple:
        """What finishing this episode changes that its records cannot give back (for undo)."""
        rewards, lengths = self._rewards, self._lengths
        full = len(rewards) == rewards.maxlen
        return (
            self.last_trail,
            self.learner.epsilon,
            rewards[0] if full else None,
            lengths[0] if full else None,
        )

    def _finish_episode(self, decay: bool = True) -> None:
        self._rewards.append(self.episode_reward)
        self._lengths.append(self.step_in_episode)
        self.last_trail = self.trail
        self.episode += 1
        self.learner.end_episode(decay=decay)
        self._start_episode()

    # -- dynamic programming ----------------------------------------------------------------

    def sweep(self, kind: str = "optimality", policy=None) -> Sweep:
        """Replace the learner's Q by one synchronous Bellman backup of it (dynamic programming).

        ``"optimality"`` backs up ``R + γ max Q(s', ·)`` (a sweep of value iteration: repeated,
        it reaches Q*); ``"evaluation"`` backs up the Bellman expectation equation of
        ``policy`` (repeated, it reaches Q^π). Sweeps and learning steps can be mixed: the
        sweep's record goes into ``log`` like a step's. For Double Q-learning both tables are
        set to the backed-up values. A sweep is a barrier for :meth:`back`.

        Parameters
        ----------
        kind : {"optimality", "evaluation"}
        policy : array_like, optional
            Needed for ``"evaluation"``: ``(n_states, 4)`` probabilities or ``(n_states,)``
            actions, never a function (see ``qwidget.engine.planning.as_policy``).

        Returns
        -------
        Sweep
            The largest change and where it happened.

        Raises
        ------
        ValueError
            For an unknown ``kind``, a missing or malformed policy; nothing changes then.
        """
        kind = checks.one_of("sweep kind", kind, SWEEPS)
        if kind == "evaluation" and policy is None:
            raise ValueError("an evaluation sweep needs a policy: sweep('evaluation', policy)")
        learner = self.learner
        old = learner.q.copy()
        new = bellman_backup(
            self.world, old, learner.gamma, policy if kind == "evaluation" else None
        )
        change = np.abs(new - old)
        state, action = (int(i) for i in np.unravel_index(int(np.argmax(change)), change.shape))
        learner.q[:] = new
        for table in (learner.q_a, learner.q_b):
            if table is not None:
                table[:] = new  # the mean of two equal tables is the backed-up Q
        record = Sweep(
            kind=kind,
            gamma=learner.gamma,
            largest_change=float(change[state, action]),
            state=state,
            action=action,
            old_q=float(old[state, action]),
            new_q=float(new[state, action]),
        )
        self.log.append(record)
        self.last = record
        self._undo.clear()
        return record

    # -- time travel ----------------------------------------------------------------------

    @property
    def undoable(self) -> int:
        """How many steps :meth:`back` can undo now."""
        return len(self._undo)

    def back(self, steps: int = 1) -> None:
        """Undo the last ``steps`` steps exactly, as if they had never been taken.

        Q (both tables for Double Q), the visit counts, ε, the agent, the episode and step
        counters, the episode's reward, the trail, the log, the learning history and the
        random streams all return to what they were, so stepping again repeats the same
        rolls, choices and updates bit for bit, unless a parameter was changed in between (an
        undo followed by a new α is the point of the exercise).

        The rules beyond one step come back too: Sarsa(λ)'s traces, n-step Sarsa's waiting
        moves, Dyna's model, and the Q values its planning changed (its draws included).

        The history starts afresh at ``train``, ``reset_all``, ``reset_agent``, a map or rule
        change (``set_world``, ``toggle_cell``), a switch of the schedule's world, a Bellman
        sweep and ``restore``, and holds at most ``undo_size`` steps.

        Raises
        ------
        ValueError
            If ``steps`` is not a positive integer or goes back further than the history;
            the message says how far back is possible. Nothing changes then.
        """
        steps = checks.positive_int("steps", steps)
        if steps > len(self._undo):
            possible = len(self._undo)
            why = (
                f"the history holds the last {possible} step{'s' if possible != 1 else ''}"
                if possible
                else "there is no step to undo"
            )
            raise ValueError(
                f"cannot go back {steps} steps: {why} (it starts afresh at Train, Reset All, "
                f"Reset Agent, map and rule edits, scheduled map changes and sweeps, and keeps "
                f"at most {self.undo_size})"
            )
        drawn = dict.fromkeys(self.learner.streams.purposes, 0)
        for _ in range(steps):
            self._unstep(self._undo.pop(), drawn)
        # The streams give back the numbers the undone steps took, so the same ones follow.
        if self.world.slip > 0.0:  # one number per step picks the outcome of a move
            self.rng.back(steps)
        if self._noise:  # and one more its reward's noise
            self.noise_rng.back(steps)
        self.learner.streams.back(drawn)

    def _unstep(self, entry: tuple, drawn: dict[str, int]) -> None:
        """Undo one step (the latest not yet undone); add the numbers it drew to ``drawn``."""
        record, ending, upcoming, pending, waiting, episode_reward, dropped, learned = entry
        learner = self.learner
        if learned is None:
            if record.update is not None:
                learner._undo_update(record.update, drawn)
            if record.previous_update is not None:
                learner._undo_update(record.previous_update, drawn)
        else:
            for updates, undo in reversed(learned):
                learner._unlearn(updates, undo, drawn)
        if pending is None:  # the step chose its action itself (not Sarsa's a' from before)
            learner._count_draws(record.choice, drawn)
        if upcoming is not None:
            learner._count_draws(upcoming, drawn)
        if ending is not None:
            last_trail, epsilon, dropped_reward, dropped_length = ending
            learner.episodes -= 1
            learner.epsilon = epsilon
            self.episode -= 1
            self._rewards.pop()
            self._lengths.pop()
            if dropped_reward is not None:
                self._rewards.appendleft(dropped_reward)
                self._lengths.appendleft(dropped_length)
            self.trail = self.last_trail[:-1]
            self.last_trail = last_trail
        else:
            self.trail.pop()
        self.state = record.state
        self.step_in_episode = record.step - 1
        self.total_steps -= 1
        self.episode_reward = episode_reward
        self._pending, self._waiting = pending, waiting
        self.log.pop()
        if dropped is not None:
            self.log.appendleft(dropped)
        self.last = self.log[-1] if self.log else None

    def run_episode(self) -> float:
        """Step until the current episode ends; return its total reward."""
        episode = self.episode
        while self.episode == episode:
            record = self.step()
        return record.episode_reward

    def train(
        self,
        episodes: int,
        progress: bool | Callable[[int, int], None] = False,
    ) -> np.ndarray:
        """Run ``episodes`` whole episodes as fast as possible.

        The rules and the random draws are those of ``step()``; only the records are skipped.
        An episode already under way counts as the first one. The one-step rules run on a
        fast path (``qwidget.engine.fast``), bit for bit the same; the rules beyond one step,
        and a world whose schedule has a switch ahead, run through ``step()`` itself, with
        no undo history kept (it is a barrier for :meth:`back` either way).

        Parameters
        ----------
        episodes : int
            How many episodes to finish.
        progress : bool or callable
            ``True`` prints a progress line; a callable is called as ``progress(done, total)``
            about a hundred times.

        Returns
        -------
        numpy.ndarray
            The total reward of each of those episodes.
        """
        episodes = checks.non_negative_int("episodes", episodes)
        if episodes == 0:
            return np.empty(0)  # as zero calls of run_episode: nothing changes
        report = _progress_reporter(progress, episodes)
        if (
            self.learner.method not in METHODS
            or self._switch_at >= 0
            or not self.learner.fast_path  # a student's own rule: only step() runs it
        ):
            return self._train_by_stepping(episodes, report)
        self._waiting = None  # a Sarsa update still waiting for a person's next move
        pending = None if self._pending is None else self._pending.action
        # The tight loop lives apart from the readable one; it updates the learner and
        # hands back what happened to the episodes, which are booked here.
        done = run_episodes(
            self.world,
            self.learner,
            self.rng,
            self.max_steps,
            (self.state, self.step_in_episode, self.episode_reward, list(self.trail), pending),
            episodes,
            report,
            self.noise_rng if self._noise else None,
        )
        self._rewards.extend(done.returns.tolist())
        self._lengths.extend(done.lengths)
        self.episode += episodes
        self.total_steps += done.steps
        self.last_trail = done.last_trail
        self._start_episode()
        # The step records of before the run would now describe a stale past, and its steps
        # kept no undo records.
        self.log.clear()
        self.last = None
        self._undo.clear()
        return done.returns

    def _train_by_stepping(self, episodes: int, report) -> np.ndarray:
        """``train`` through ``step()``: the same run, with its records made and dropped."""
        returns = np.empty(episodes)
        every = max(1, episodes // 100)
        self._undo = deque(maxlen=0)  # no history: train is a barrier
        try:
            for done in range(episodes):
                returns[done] = self.run_episode()
                if report is not None and ((done + 1) % every == 0 or done + 1 == episodes):
                    report(done + 1, episodes)
        finally:
            self._undo = deque(maxlen=self.undo_size)
            # As after the fast path: the records of before would describe a stale past.
            self.log.clear()
            self.last = None
        return returns

    # -- statistics -----------------------------------------------------------------------

    @property
    def position(self) -> tuple[int, int]:
        """The agent's ``(x, y)``."""
        return self.world.position(self.state)

    @property
    def episode_rewards(self) -> np.ndarray:
        """Total reward of each finished episode (the last ``history_size`` of them)."""
        return np.fromiter(self._rewards, dtype=float, count=len(self._rewards))

    @property
    def episode_lengths(self) -> np.ndarray:
        """Steps of each finished episode (the last ``history_size`` of them)."""
        return np.fromiter(self._lengths, dtype=np.int64, count=len(self._lengths))

    def average_reward(self, window: int = AVERAGE_WINDOW) -> float:
        """Mean total reward of the last ``window`` finished episodes; 0.0 before the first."""
        window = checks.positive_int("window", window)
        if not self._rewards:
            return 0.0
        recent = list(self._rewards)[-int(window) :]
        return float(sum(recent) / len(recent))

    # -- state ----------------------------------------------------------------------------

    def snapshot(self) -> SimulationState:
        """Everything that changes as the simulation runs, frozen (arrays are copies).

        :meth:`restore` brings this simulation, or another made with the same world, learner
        parameters and :meth:`config`, back to exactly this moment: the next steps draw the
        same random numbers and give the same records.
        """
        return SimulationState(
            learner=self.learner.get_state(),
            world=self.world,
            state=self.state,
            episode=self.episode,
            step_in_episode=self.step_in_episode,
            total_steps=self.total_steps,
            episode_reward=self.episode_reward,
            trail=tuple(self.trail),
            last_trail=tuple(self.last_trail),
            pending=self._pending,
            episode_rewards=tuple(self._rewards),
            episode_lengths=tuple(self._lengths),
            random=self.rng.get_state(),
            log=tuple(self.log),
            waiting=self._waiting,
            noise_random=self.noise_rng.get_state(),
        )

    def restore(self, snapshot: SimulationState) -> None:
        """Go back to a :meth:`snapshot`, after checking that it fits together.

        Raises
        ------
        ValueError
            If the snapshot's world has another size, the agent stands on a closed cell, the
            counters contradict each other or the history, a closed cell has Q values or is in
            the learner's memory (traces, waiting moves, Dyna's model), or the learner's part
            is invalid (see :meth:`QLearner.set_state`). Nothing changes then.
        """
        if not isinstance(snapshot, SimulationState):
            raise ValueError(f"snapshot must be a qwidget SimulationState, got {snapshot!r}")
        world = snapshot.world
        if not isinstance(world, GridWorld) or (world.rows, world.cols) != (
            self.world.rows,
            self.world.cols,
        ):
            raise ValueError(
                f"the snapshot's world {world!r} does not have this simulation's size "
                f"({self.world.cols}x{self.world.rows})"
            )
        _check_position(world, snapshot, self.max_steps, self.history_size)
        learner = snapshot.learner
        for name in ("q", "q_a", "q_b"):
            table = getattr(learner, name)
            if table is None:
                continue
            table = np.asarray(table, dtype=float)
            closed = ~world.open_states
            if table.shape == (world.n_states, world.n_actions) and np.any(table[closed] != 0):
                state = int(np.flatnonzero(closed & (table != 0.0).any(axis=1))[0])
                raise ValueError(
                    "Q of terminal and wall states must be 0, and of pits (the agent never "
                    f"stands on one): {name}[{state}] is {table[state].tolist()}"
                )
        remembered = sorted(self.learner.memory_states(learner.memory))
        closed = [state for state in remembered if not world.open_states[state]]
        if closed:
            raise ValueError(
                f"the learner's memory holds moves from {world.position(closed[0])}, which is not "
                "an open cell of the map"
            )
        pending = snapshot.pending
        chooses_next = self.learner.chooses_next
        if pending is not None and (
            not isinstance(pending, Choice) or pending.state != snapshot.state or not chooses_next
        ):
            raise ValueError("the saved pending choice does not belong to the agent's state")
        waiting = snapshot.waiting
        if waiting is not None and (
            not chooses_next
            or pending is not None
            or not isinstance(waiting, tuple)
            or len(waiting) != 4
            or waiting[3] != snapshot.state
            or not all(checks.is_int(waiting[i]) for i in (0, 1, 3))
            or not (0 <= waiting[0] < world.n_states and world.open_states[waiting[0]])
            or not 0 <= waiting[1] < world.n_actions
        ):
            raise ValueError(
                "the waiting Sarsa update must be (s, a, r, s') with s' the agent's state, "
                f"for a learner of a Sarsa rule with no pending choice; got {waiting!r}"
            )
        if waiting is not None:
            checks.finite("the waiting update's reward", waiting[2])
        rng = UniformStream(self.seed)
        rng.set_state(snapshot.random)
        noise_rng = UniformStream(_derived_seed(self.seed))
        if snapshot.noise_random is not None:  # None: afresh from the seed (an older file)
            noise_rng.set_state(snapshot.noise_random)
        self.learner.set_state(learner)  # checks its part, then applies it

        self.world = world
        self._follow_rules()
        self.rng, self.noise_rng = rng, noise_rng
        self.state = snapshot.state
        self.episode = snapshot.episode
        self.step_in_episode = snapshot.step_in_episode
        self.total_steps = snapshot.total_steps
        self.episode_reward = float(snapshot.episode_reward)
        self.trail = list(snapshot.trail) or [snapshot.state]
        self.last_trail = list(snapshot.last_trail)
        self._pending = pending
        self._waiting = snapshot.waiting
        self._rewards = deque(snapshot.episode_rewards, maxlen=self.history_size)
        self._lengths = deque(snapshot.episode_lengths, maxlen=self.history_size)
        self.log = deque(snapshot.log, maxlen=self.log_size)
        self.last = self.log[-1] if self.log else None
        self._undo.clear()
        self._follow_schedule()

    # -- saving ---------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """The whole experiment as JSON-ready values (see ``qwidget.engine.experiment``)."""
        return experiment.encode(self.learner.config(), self.config(), self.snapshot())

    @classmethod
    def from_dict(cls, data: dict) -> Simulation:
        """Rebuild a simulation from :meth:`to_dict`'s output, checking every part.

        Raises
        ------
        ValueError
            If anything is missing, of the wrong shape or out of range.
        """
        try:
            saved = experiment.decode(data)
            learner = QLearner(**saved.learner)
            schedule = saved.simulation.get("schedule")
            first = saved.snapshot.world if schedule is None else schedule[0][1]
            sim = cls(first, learner, **saved.simulation)
            sim.restore(saved.snapshot)
        except (KeyError, TypeError, IndexError, AttributeError, OverflowError) as error:
            raise ValueError(f"incomplete or malformed experiment: {error!r}") from None
        return sim

    def save(self, path) -> None:
        """Write the whole experiment to ``path`` as JSON (see ``qwidget.engine.experiment``).

        The file is written to a temporary name and renamed, so a failed save leaves any old
        file intact.
        """
        experiment.write(path, self.to_dict())

    @classmethod
    def load(cls, path) -> Simulation:
        """Read an experiment written by ``save``.

        Raises
        ------
        ValueError
            If the file is not a qwidget experiment, is corrupt, or is from a newer version;
            the message starts with the file's name.
        """
        data = experiment.read(path)
        try:
            return cls.from_dict(data)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None

    def __repr__(self) -> str:
        return (
            f"<Simulation {self.world!r} {self.learner.method} episode={self.episode} "
            f"step={self.step_in_episode}>"
        )


def _derived_seed(seed: int | None) -> int | None:
    # A different stream from the learner's, so slips and choices are independent (and
    # from the slips', for the rewards' noise).
    if seed is None:
        return None
    return int(np.random.SeedSequence([seed, 1]).generate_state(1)[0])


def _check_schedule(schedule, world: GridWorld) -> tuple[tuple[int, GridWorld], ...] | None:
    """``schedule`` as a tuple of ``(steps, world)`` pairs, checked (see ``Simulation``)."""
    if schedule is None:
        return None
    example = "e.g. qw.presets.schedule('BlockingMaze')"
    if isinstance(schedule, (str, bytes)) or not hasattr(schedule, "__iter__"):
        raise ValueError(
            f"schedule must be a list of (steps, world) pairs, {example}; got {schedule!r}"
        )
    checked = []
    for entry in schedule:
        if isinstance(entry, (str, bytes)) or not (hasattr(entry, "__len__") and len(entry) == 2):
            raise ValueError(
                f"each entry of the schedule must be a (steps, world) pair, got {entry!r}"
            )
        steps, later = entry
        steps = checks.non_negative_int("a schedule's step count", steps)
        if not isinstance(later, GridWorld):
            raise ValueError(
                f"the schedule's world at step {steps} must be a qwidget.GridWorld, got {later!r}"
            )
        if (later.rows, later.cols) != (world.rows, world.cols):
            raise ValueError(
                f"the schedule's world at step {steps} is {later.cols}x{later.rows} but the "
                f"simulation's is {world.cols}x{world.rows}: every world must have one size"
            )
        if checked and steps <= checked[-1][0]:
            raise ValueError(
                f"the schedule's step counts must increase, got {steps} after {checked[-1][0]}"
            )
        checked.append((steps, later))
    if not checked or checked[0][0] != 0 or checked[0][1] != world:
        raise ValueError(f"a schedule starts with (0, world), the simulation's world ({example})")
    return tuple(checked)


def _progress_reporter(progress, total: int) -> Callable[[int, int], None] | None:
    if callable(progress):
        return progress
    if progress:

        def show(done: int, total: int) -> None:
            end = "\n" if done == total else ""
            print(f"\rtraining: {done}/{total} episodes", end=end, flush=True)

        return show
    return None


def _check_position(world: GridWorld, snap: SimulationState, max_steps: int, kept: int) -> None:
    """That the agent, the episode and the history of ``snap`` fit together in ``world``."""
    state = snap.state
    if not (checks.is_int(state) and 0 <= state < world.n_states and world.open_states[state]):
        raise ValueError(f"the agent's state {state!r} is not an open cell of the map")
    for name in ("trail", "last_trail"):
        trail = getattr(snap, name)
        if len(trail) > max_steps + 1:  # an episode's trail: the start and one state per step
            raise ValueError(f"{name} must be a list of at most {max_steps + 1} states")
        for visited in trail:
            if not (checks.is_int(visited) and 0 <= visited < world.n_states):
                raise ValueError(f"trail state {visited!r} is not in 0..{world.n_states - 1}")
    trail = snap.trail
    if trail and (trail[-1] != state or not all(world.open_states[t] for t in trail)):
        raise ValueError("the trail must run through open cells and end at the agent's state")
    rewards, lengths = snap.episode_rewards, snap.episode_lengths
    if len(rewards) != len(lengths):
        raise ValueError(
            f"episode_rewards has {len(rewards)} entries but episode_lengths has {len(lengths)}"
        )
    for reward in (*rewards, snap.episode_reward):
        checks.finite("episode_rewards", reward)
    if not all(checks.is_int(n) and 1 <= n <= max_steps for n in lengths):
        raise ValueError(f"episode_lengths must be in 1..max_steps ({max_steps})")
    episode = checks.non_negative_int("episode", snap.episode)
    if len(rewards) > min(episode, kept):
        raise ValueError(f"{len(rewards)} episodes of history but only {episode} finished")
    steps = checks.non_negative_int("step_in_episode", snap.step_in_episode)
    if steps >= max_steps:
        raise ValueError(
            f"step_in_episode {steps} must be below max_steps ({max_steps}): "
            "an episode that long has already ended"
        )
    if len(trail) > steps + 1:
        raise ValueError(
            f"the trail has {len(trail)} states but the episode has taken only {steps} steps"
        )
    total = checks.non_negative_int("total_steps", snap.total_steps)
    if total < sum(lengths) + steps:
        raise ValueError(
            f"total_steps {total} is less than the steps of the saved episodes and the "
            f"current one ({sum(lengths) + steps})"
        )
