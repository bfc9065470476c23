"""The learner: a Q table, ε-greedy choices and the tabular update rules.

Every choice and every update comes back as a small frozen record (:class:`Choice`,
:class:`Update`, :class:`Planning`, in :mod:`~qwidget.engine.records`) holding each number
involved, so the widget's panels and the lessons can show the arithmetic instead of re-doing it.

Four rules learn from one transition at a time (:data:`METHODS`). Four more, from Sutton &
Barto's chapters 7, 8 and 12, learn from more than the last transition
(:data:`BEYOND_ONE_STEP`), and keep what they need between steps in the learner:

``"n-step-sarsa"``
    The last ``n_step`` moves wait in a buffer; once it holds n of them, the oldest pair is
    updated toward the n-step return ``R1 + γ R2 + ... + γ^(n-1) Rn + γ^n Q(S_n, A_n)``. When
    the episode ends the pairs still waiting are updated with the shortened returns: to the
    terminal reward alone, or, if the episode was cut off by a time limit, still bootstrapping
    from ``Q(s', a')``. ``n_step=1`` is one-step Sarsa, bit for bit.
``"sarsa-lambda"``
    Sarsa(λ) with replacing traces: the pair just taken gets eligibility 1, every pair's Q moves
    by ``α δ z`` with the one TD error δ of the step, then every trace decays by γλ. Traces
    start afresh at each episode; a trace that has decayed below :data:`TRACE_CUTOFF` is
    dropped, so the learner keeps only the few pairs of the recent past (a sparse dict, never
    a table) and a step costs the same however long the episode. ``lam=0`` is one-step Sarsa,
    bit for bit.
``"dyna-q"`` and ``"dyna-q+"``
    Q-learning from the real move, then a model (the last outcome seen of each pair tried)
    and ``planning_steps`` simulated Q-learning updates on pairs drawn uniformly from those in
    the model. Dyna-Q+ plans with the bonus ``κ √τ`` added to the modelled reward of a pair
    not tried for τ real steps, and, as in the book's Figure 8.4, also plans from the actions
    never tried in a state it has seen, modelled as staying put for a reward of 0.
    ``planning_steps=0`` is Q-learning, bit for bit.
"""

from __future__ import annotations

import math
import warnings
from collections import deque

import numpy as np

from . import checks
from .randomness import Streams
from .records import NO_PLANNING, Choice, Planning, Update, make_record
from .state import LearnerState

__all__ = [
    "QLearner",
    "Choice",
    "Update",
    "Planning",
    "METHODS",
    "BEYOND_ONE_STEP",
    "ALL_METHODS",
    "TRACE_CUTOFF",
    "StepSizeWarning",
]

#: The one-step update rules a :class:`QLearner` knows, with the name each goes by in the
#: lessons (the rules ``train_batch`` and the fast ``Simulation.train`` run).
METHODS = {
    "q-learning": "Q-learning",
    "sarsa": "Sarsa",
    "expected-sarsa": "Expected Sarsa",
    "double-q": "Double Q-learning",
}

#: The rules that learn from more than the last transition (see the module's docstring).
BEYOND_ONE_STEP = {
    "n-step-sarsa": "n-step Sarsa",
    "sarsa-lambda": "Sarsa(λ)",
    "dyna-q": "Dyna-Q",
    "dyna-q+": "Dyna-Q+",
}

#: Every rule a :class:`QLearner` knows.
ALL_METHODS = METHODS | BEYOND_ONE_STEP

#: The rules that bootstrap from the next action a', which is therefore chosen before they
#: learn (and after a person's move, waits for the person's next move).
CHOOSES_NEXT = frozenset({"sarsa", "n-step-sarsa", "sarsa-lambda"})
#: The rules whose target is ``R + γ max Q(s', ·)``.
_MAX_TARGET = frozenset({"q-learning", "dyna-q", "dyna-q+"})
_PLANNING = frozenset({"dyna-q", "dyna-q+"})

#: A Sarsa(λ) trace smaller than this is dropped: it would move Q by less than 1/10,000 of the
#: step's ``α δ``. With γλ = 0.855 (γ 0.95, λ 0.9) a pair keeps its trace for 58 steps.
TRACE_CUTOFF = 1e-4

#: The learner's random streams, one per purpose (see ``qwidget.engine.randomness.Streams``):
#: ``choices`` gives the ε roll and, when it explores, the random action; ``ties`` breaks ties
#: between equal Q values; ``coin`` is Double Q's choice of the table to update. Dyna's
#: learners have a fourth, ``planning``, which draws the pairs to plan from.
STREAMS = ("choices", "ties", "coin")
PLANNING_STREAMS = (*STREAMS, "planning")

#: The parameters only some rules use, and which: ``config()`` lists those of its rule.
RULE_PARAMETERS = {
    "n_step": ("n-step-sarsa",),
    "lam": ("sarsa-lambda",),
    "planning_steps": ("dyna-q", "dyna-q+"),
    "kappa": ("dyna-q+",),
}


class StepSizeWarning(UserWarning):
    """A step-size schedule outside the range in which Q-learning is proven to converge."""


_unit_interval = checks.unit_interval


def _check_rule_parameter(name: str, value: object):
    """``n_step``, ``lam``, ``planning_steps`` or ``kappa`` checked (see ``QLearner``)."""
    if name == "n_step":
        return checks.positive_int(name, value)
    if name == "lam":
        return checks.unit_interval(name, value)
    if name == "planning_steps":
        return checks.non_negative_int(name, value)
    return checks.at_least(name, value, 0.0)  # kappa


def epsilon_greedy_value(row: list[float], epsilon: float) -> float:
    """The expected Q of a state whose Q values are ``row`` under an ε-greedy policy.

    Each action gets ε / n; the best ones share the remaining 1 - ε. Summed in action order
    with plain floats, so every caller gets the same bits.
    """
    best = max(row)
    n_best = row.count(best)
    explore = epsilon / len(row)
    exploit = (1.0 - epsilon) / n_best
    value = 0.0
    for q in row:
        value += (explore + exploit) * q if q == best else explore * q
    return value


def _best_actions(row: list[float]) -> tuple[int, ...]:
    """The indices of the largest value in ``row``, in order (several when tied)."""
    best = max(row)
    if row.count(best) == 1:  # the usual case, two C-level scans
        return (row.index(best),)
    return tuple(action for action, value in enumerate(row) if value == best)


def check_method(method: str) -> str:
    """Return ``method`` if it is a known update rule, else raise a ``ValueError`` listing them."""
    return checks.one_of("method", method, ALL_METHODS)


class QLearner:
    """A tabular learner with an ε-greedy behaviour policy.

    Parameters
    ----------
    n_states : int
        Rows of the Q table.
    alpha : float
        Step size in (0, 1].
    gamma : float
        Discount in [0, 1].
    epsilon : float
        Probability in [0, 1] of a random action.
    epsilon_decay : float
        Factor in [0, 1] applied to ε once per episode (1 keeps ε fixed).
    epsilon_min : float
        Floor in [0, 1] that decay never goes below.
    method : str
        The update rule: one of :data:`METHODS` (``"q-learning"``, ``"sarsa"``,
        ``"expected-sarsa"``, ``"double-q"``) or of :data:`BEYOND_ONE_STEP`
        (``"n-step-sarsa"``, ``"sarsa-lambda"``, ``"dyna-q"``, ``"dyna-q+"``; see the module's
        docstring).
    seed : int or None
        Seeds the learner's random streams (choices, ties, Double Q's coin, Dyna's planning).
    alpha_exponent : float or None
        If given, the step size of Q(s, a) on its n-th update is ``1 / n ** alpha_exponent``
        instead of ``alpha``. Any exponent in (0, 1] is accepted, but only those in (0.5, 1]
        meet the convergence theorem's conditions (the step sizes sum to infinity, their
        squares to a finite number); an exponent of 0.5 or less makes the squares' sum diverge
        too, and a :class:`StepSizeWarning` says so. Only for the one-step rules: the others
        use the constant ``alpha``.
    n_actions : int
        Columns of the Q table (4 in a gridworld).
    n_step : int
        n-step Sarsa's n, 1 or more (1 is one-step Sarsa).
    lam : float
        Sarsa(λ)'s λ in [0, 1] (0 is one-step Sarsa, 1 a Monte Carlo-like update).
    planning_steps : int
        Dyna's simulated updates after each real step, 0 or more (0 is Q-learning).
    kappa : float
        Dyna-Q+'s exploration bonus weight κ ≥ 0: planning adds ``κ √τ`` to the reward of a
        pair not tried for τ real steps.

    The last four are checked whatever the method and used only by the rules named; the
    ``visits`` table counts the updates of each pair the agent took (for n-step Sarsa when the
    pair's delayed update is made; Sarsa(λ)'s trace updates and Dyna's planning updates are
    not counted).

    Attributes
    ----------
    q : numpy.ndarray
        ``(n_states, n_actions)`` the values the learner acts on.
    visits : numpy.ndarray
        ``(n_states, n_actions)`` int64 update counts (see above).
    chooses_next : bool
        Whether the rule bootstraps from the next action a' (the Sarsa rules), which is then
        chosen before it learns.

    Raises
    ------
    ValueError
        If a parameter is outside its range, not finite, or the method is unknown.

    Warns
    -----
    StepSizeWarning
        If ``alpha_exponent`` is 0.5 or less (here and in :meth:`set_params`).
    """

    #: Whether ``Simulation.train`` may run this learner's rule in its fast loop, which
    #: re-implements the engine's rules; a learner with another rule sets it False.
    fast_path = True

    def __init__(
        self,
        n_states: int,
        alpha: float = 0.1,
        gamma: float = 0.9,
        epsilon: float = 0.3,
        epsilon_decay: float = 1.0,
        epsilon_min: float = 0.0,
        method: str = "q-learning",
        seed: int | None = None,
        alpha_exponent: float | None = None,
        n_actions: int = 4,
        n_step: int = 4,
        lam: float = 0.9,
        planning_steps: int = 10,
        kappa: float = 1e-4,
    ) -> None:
        self.n_states = checks.positive_int("n_states", n_states)
        self.n_actions = checks.positive_int("n_actions", n_actions)
        self.seed = checks.seed(seed)
        self.method = check_method(method)
        self.alpha = _unit_interval("alpha", alpha, open_left=True)
        self.gamma = _unit_interval("gamma", gamma)
        self.initial_epsilon = _unit_interval("epsilon", epsilon)
        self.epsilon_decay = _unit_interval("epsilon_decay", epsilon_decay)
        self.epsilon_min = _unit_interval("epsilon_min", epsilon_min)
        self.n_step = _check_rule_parameter("n_step", n_step)
        self.lam = _check_rule_parameter("lam", lam)
        self.planning_steps = _check_rule_parameter("planning_steps", planning_steps)
        self.kappa = _check_rule_parameter("kappa", kappa)
        self.alpha_exponent = self._check_exponent(alpha_exponent)
        # Told apart once, not by comparing names at every step.
        self._one_step = self.method in METHODS
        self._max_target = self.method in _MAX_TARGET
        self.chooses_next = self.method in CHOOSES_NEXT
        self._plans = self.method in _PLANNING
        self._bonus = self.method == "dyna-q+"
        self.reset()

    def _check_exponent(self, value: float | None) -> float | None:
        if value is None:
            return None
        number = _unit_interval("alpha_exponent", value, open_left=True)
        if self.method not in METHODS:
            raise ValueError(
                f"alpha_exponent is for the one-step rules ({', '.join(METHODS)}); "
                f"{self.method} uses the constant alpha, got alpha_exponent={value!r}"
            )
        if number <= 0.5:
            # Accepted, since a student may want to see what happens, but not silently:
            # with 1/n^p and p <= 0.5 the sum of the squared step sizes diverges.
            warnings.warn(
                StepSizeWarning(
                    f"alpha_exponent={value!r} is outside the convergence theorem's range "
                    "0.5 < p <= 1: with step sizes 1/n**p the sum of their squares diverges, "
                    "so Q-learning is not guaranteed to converge to Q*"
                ),
                stacklevel=3,
            )
        return number

    # -- state ----------------------------------------------------------------------------

    def reset(self) -> None:
        """Q to zeros, ε to its start value, visit counts to zero, the generator re-seeded;
        traces, the n-step buffer and Dyna's model forgotten."""
        shape = (self.n_states, self.n_actions)
        self.q = np.zeros(shape)
        # Double Q-learning keeps two tables; ``q`` is then their mean, the estimate it acts on.
        self.q_a = np.zeros(shape) if self.method == "double-q" else None
        self.q_b = np.zeros(shape) if self.method == "double-q" else None
        self.visits = np.zeros(shape, dtype=np.int64)
        self.epsilon = self.initial_epsilon
        self.episodes = 0
        self.streams = Streams(self.seed, self._purposes())
        self._clear_memory()

    def _purposes(self) -> tuple[str, ...]:
        return PLANNING_STREAMS if self.method in _PLANNING else STREAMS

    def _clear_memory(self) -> None:
        # n-step Sarsa: the (s, a, r) of the moves whose update waits for n more rewards, and
        # the n those updates were set up with (a new n_step applies once none is waiting).
        self._buffer: deque[tuple[int, int, float]] = deque()
        self._n_in_force = self.n_step
        # Sarsa(λ): eligibility of each pair with a trace, keyed by ``state * n_actions +
        # action``. Each step builds a new dict and never changes an old one, so the undo
        # history can keep the old one as it is.
        self._traces: dict[int, float] = {}
        # Dyna: the last outcome (reward, next state, terminated) of each pair in the model,
        # the pairs in the order they entered it (drawn uniformly by index), and for
        # Dyna-Q+ the real step at which each was last tried and the count of real steps.
        self._model: dict[int, tuple[float, int, bool]] = {}
        self._pairs: list[int] = []
        self._last_tried: dict[int, int] = {}
        self._clock = 0

    def set_params(self, **params) -> None:
        """Change ``alpha``, ``gamma``, ``epsilon``, ``epsilon_decay``, ``epsilon_min``,
        ``alpha_exponent``, ``n_step``, ``lam``, ``planning_steps`` or ``kappa`` in place,
        keeping what was learned.

        All values are checked before any is applied, so a bad one changes nothing. A new
        ``n_step`` applies once no n-step update is waiting (from the next episode).

        Raises
        ------
        ValueError
            If a name is unknown or a value is outside its range.

        Warns
        -----
        StepSizeWarning
            If ``alpha_exponent`` is 0.5 or less, as in the constructor.
        """
        checked = {}
        for name, value in params.items():
            if name == "alpha":
                checked[name] = _unit_interval(name, value, open_left=True)
            elif name in ("gamma", "epsilon", "epsilon_decay", "epsilon_min"):
                checked[name] = _unit_interval(name, value)
            elif name == "alpha_exponent":
                checked[name] = self._check_exponent(value)
            elif name in RULE_PARAMETERS:
                checked[name] = _check_rule_parameter(name, value)
            else:
                allowed = (
                    "alpha, gamma, epsilon, epsilon_decay, epsilon_min, alpha_exponent, "
                    "n_step, lam, planning_steps, kappa"
                )
                raise ValueError(f"unknown parameter {name!r}; allowed: {allowed}")
        for name, value in checked.items():
            setattr(self, name, value)
        if "epsilon" in checked:
            self.initial_epsilon = checked["epsilon"]
        if "n_step" in checked and not self._buffer:
            self._n_in_force = self.n_step

    def config(self) -> dict:
        """The arguments this learner was made with (as now set): ``QLearner(**config)``
        makes a fresh learner with the same parameters and seed.

        ``n_step``, ``lam``, ``planning_steps`` and ``kappa`` are listed only for the rules
        that use them (see ``RULE_PARAMETERS``).
        """
        config = {
            "n_states": self.n_states,
            "alpha": self.alpha,
            "gamma": self.gamma,
            "epsilon": self.initial_epsilon,
            "epsilon_decay": self.epsilon_decay,
            "epsilon_min": self.epsilon_min,
            "method": self.method,
            "seed": self.seed,
            "alpha_exponent": self.alpha_exponent,
            "n_actions": self.n_actions,
        }
        for name, methods in RULE_PARAMETERS.items():
            if self.method in methods:
                config[name] = getattr(self, name)
        return config

    def get_state(self) -> LearnerState:
        """What this learner has learned and where its random stream stands (copies).

        ``set_state`` of the result brings this learner, or another made with the same
        :meth:`config`, back to exactly this moment. ``memory`` holds, as JSON-ready lists,
        what the rules beyond one step keep between steps: n-step Sarsa's waiting moves
        (``{"buffer": [[s, a, r], ...], "n_step": n}``), Sarsa(λ)'s traces
        (``{"traces": [[s, a, z], ...]}``) and Dyna's model (``{"model": [[s, a, r, s',
        terminated], ...]}``, Dyna-Q+ with the step each pair was last tried at the end of
        each entry, and ``"clock"``, the real steps so far).
        """
        double = self.method == "double-q"
        return LearnerState(
            q=self.q.copy(),
            q_a=self.q_a.copy() if double else None,
            q_b=self.q_b.copy() if double else None,
            visits=self.visits.copy(),
            epsilon=self.epsilon,
            episodes=self.episodes,
            random=self.streams.get_state(),
            memory=self._memory(),
        )

    def _memory(self) -> dict:
        """The memory of :meth:`get_state`: plain lists, only what the rule keeps."""
        width = self.n_actions
        if self.method == "n-step-sarsa":
            if not self._buffer:
                return {}
            return {"buffer": [list(entry) for entry in self._buffer], "n_step": self._n_in_force}
        if self.method == "sarsa-lambda":
            if not self._traces:
                return {}
            return {"traces": [[*divmod(pair, width), z] for pair, z in self._traces.items()]}
        if self._plans:
            if not self._pairs:
                return {}
            model = []
            for pair in self._pairs:
                reward, next_state, terminated = self._model[pair]
                entry = [*divmod(pair, width), reward, next_state, terminated]
                if self._bonus:
                    entry.append(self._last_tried[pair])
                model.append(entry)
            memory = {"model": model}
            if self._bonus:
                memory["clock"] = self._clock
            return memory
        return {}

    def set_state(self, state: LearnerState) -> None:
        """Restore a :class:`~qwidget.engine.state.LearnerState`, checking every part first.

        Raises
        ------
        ValueError
            If a table has the wrong shape or holds non-finite values, Double Q's tables are
            missing or ``q`` is not their mean, visit counts are not non-negative whole
            numbers, ε, the episode count or the random state are out of range, or the
            memory does not fit the rule (see :meth:`get_state`). Nothing changes then.
        """
        if not isinstance(state, LearnerState):
            raise ValueError(f"state must be a qwidget LearnerState, got {state!r}")
        shape = (self.n_states, self.n_actions)
        q = _checked_table("q", state.q, shape)
        double = self.method == "double-q"
        q_a = _checked_table("q_a", state.q_a, shape) if double else None
        q_b = _checked_table("q_b", state.q_b, shape) if double else None
        # Double Q-learning acts on the mean of its two tables; every update keeps it so.
        if double and not np.array_equal(q, 0.5 * (q_a + q_b)):
            raise ValueError("q must be the mean of q_a and q_b for double-q")
        visits = np.asarray(state.visits)
        if visits.shape != shape:
            raise ValueError(f"visits has shape {visits.shape}, the learner needs {shape}")
        if not (
            np.all(np.isfinite(visits))
            and np.all(visits >= 0)
            and np.all(visits == np.round(visits))
            and np.all(visits <= 2**53)
        ):
            raise ValueError("visits must be non-negative whole numbers")
        epsilon = checks.unit_interval("epsilon", state.epsilon)
        episodes = checks.non_negative_int("episodes", state.episodes)
        streams = Streams(self.seed, self._purposes())
        if state.random is not None:  # None: start afresh from the seed (an old file)
            streams.set_state(state.random)
        memory = self._read_memory(state.memory)
        self.q[:] = q
        if double:
            self.q_a[:] = q_a
            self.q_b[:] = q_b
        self.visits[:] = visits.astype(np.int64)
        self.epsilon, self.episodes, self.streams = epsilon, episodes, streams
        self._clear_memory()
        for name, value in memory.items():
            setattr(self, name, value)

    def memory_states(self, memory: dict) -> set[int]:
        """The states whose Q values ``memory`` (as in :meth:`get_state`) would go on to
        change: the moves waiting in an n-step buffer, the pairs with a trace, the pairs of a
        Dyna model. ``Simulation.restore`` checks that they are open cells.

        Raises
        ------
        ValueError
            If ``memory`` does not fit the rule (as :meth:`set_state`).
        """
        parsed = self._read_memory(memory)
        width = self.n_actions
        if "_buffer" in parsed:
            return {entry[0] for entry in parsed["_buffer"]}
        if "_traces" in parsed:
            return {pair // width for pair in parsed["_traces"]}
        return {pair // width for pair in parsed.get("_pairs", ())}

    def _read_memory(self, memory) -> dict:
        """``memory`` checked against the rule, as the attributes it sets (none if empty)."""
        if not isinstance(memory, dict):
            raise ValueError(f"the learner's memory must be a dict, got {memory!r}")
        if not memory:
            return {}
        expected = {
            "n-step-sarsa": {"buffer", "n_step"},
            "sarsa-lambda": {"traces"},
            "dyna-q": {"model"},
            "dyna-q+": {"model", "clock"},
        }.get(self.method)
        if expected is None:
            raise ValueError(f"{self.method} keeps no memory between steps, got {memory!r}")
        if set(memory) != expected:
            raise ValueError(
                f"{self.method}'s memory holds {', '.join(sorted(expected))}, got {sorted(memory)}"
            )
        if self.method == "n-step-sarsa":
            return self._read_buffer(memory)
        if self.method == "sarsa-lambda":
            return self._read_traces(memory["traces"])
        return self._read_model(memory)

    def _read_entries(self, name: str, entries, length: int) -> list:
        if not (
            isinstance(entries, (list, tuple))
            and entries
            and all(isinstance(e, (list, tuple)) and len(e) == length for e in entries)
        ):
            raise ValueError(f"the {name} must be a non-empty list of {length}-item entries")
        for entry in entries:
            self._check_state(entry[0])
            self._check_action(entry[1])
        return entries

    def _read_buffer(self, memory: dict) -> dict:
        entries = self._read_entries("n-step buffer", memory["buffer"], 3)
        n = checks.positive_int("the n-step buffer's n_step", memory["n_step"])
        if len(entries) >= n:
            raise ValueError(
                f"the n-step buffer holds {len(entries)} moves but an update waits for at most "
                f"n - 1 = {n - 1}"
            )
        buffer = deque(
            (int(s), int(a), checks.finite("the n-step buffer's reward", r)) for s, a, r in entries
        )
        return {"_buffer": buffer, "_n_in_force": n}

    def _read_traces(self, entries) -> dict:
        entries = self._read_entries("traces", entries, 3)
        traces = {}
        for s, a, z in entries:
            trace = checks.finite("a trace", z)
            if not TRACE_CUTOFF <= trace <= 1.0:
                raise ValueError(f"a trace must be in [{TRACE_CUTOFF:g}, 1], got {z!r}")
            pair = int(s) * self.n_actions + int(a)
            if pair in traces:
                raise ValueError(f"the traces list the pair ({s}, {a}) twice")
            traces[pair] = trace
        return {"_traces": traces}

    def _read_model(self, memory: dict) -> dict:
        length = 6 if self._bonus else 5
        entries = self._read_entries("model", memory["model"], length)
        clock = checks.non_negative_int("the model's clock", memory["clock"]) if self._bonus else 0
        model, last_tried, pairs = {}, {}, []
        for entry in entries:
            s, a, reward, next_state, terminated = entry[:5]
            next_state = self._check_state(next_state)
            if not isinstance(terminated, bool):
                raise ValueError(f"a model entry's terminated must be true or false, got {entry!r}")
            pair = int(s) * self.n_actions + int(a)
            if pair in model:
                raise ValueError(f"the model lists the pair ({s}, {a}) twice")
            model[pair] = (checks.finite("a model entry's reward", reward), next_state, terminated)
            pairs.append(pair)
            if self._bonus:
                tried = checks.non_negative_int("a model entry's last step", entry[5])
                if tried > clock:
                    raise ValueError(
                        f"a model entry was last tried at step {tried}, after the clock ({clock})"
                    )
                last_tried[pair] = tried
        return {"_model": model, "_pairs": pairs, "_last_tried": last_tried, "_clock": clock}

    def end_episode(self, decay: bool = True) -> None:
        """Count an episode as finished and decay ε once, never below ``epsilon_min``.

        ``decay=False`` counts it without decaying ε (an episode a person's move ended).
        Sarsa(λ)'s traces and n-step Sarsa's waiting moves are dropped: tell :meth:`learn`
        of the episode's last move (``terminated`` or ``truncated``) to have them applied.
        """
        self.episodes += 1
        if decay:
            self.epsilon = max(self.epsilon_min, self.epsilon * self.epsilon_decay)
        if not self._one_step:  # the one-step rules keep nothing (and train calls this a lot)
            self._new_episode()

    def _new_episode(self) -> None:
        """Forget what belonged to the episode under way: traces and waiting moves."""
        if self._traces:
            self._traces = {}
        if self._buffer:
            self._buffer = deque()
        self._n_in_force = self.n_step

    def _map_changed(self, open_states: np.ndarray) -> None:
        """The map was edited (``Simulation.set_world``): the traces and waiting moves of the
        episode under way are dropped (they describe moves on the old map), and so are the
        model's pairs from cells that are no longer open; the rest of the model is kept,
        stale where the map changed, which is what Dyna-Q+ is for."""
        self._new_episode()
        if self._pairs:
            width = self.n_actions
            kept = [pair for pair in self._pairs if open_states[pair // width]]
            for pair in self._pairs:
                if not open_states[pair // width]:
                    del self._model[pair]
                    self._last_tried.pop(pair, None)
            self._pairs = kept

    # -- what the rules beyond one step keep, for the widget's views --------------------------

    @property
    def traces(self) -> np.ndarray:
        """``(n_states, n_actions)`` Sarsa(λ)'s eligibility of each pair now (a new array;
        zeros for the other rules)."""
        table = np.zeros(self.n_states * self.n_actions)
        for pair, trace in self._traces.items():
            table[pair] = trace
        return table.reshape(self.n_states, self.n_actions)

    @property
    def active_traces(self) -> int:
        """How many pairs have a trace (Sarsa(λ)): the pairs the next update will move."""
        return len(self._traces)

    @property
    def waiting_moves(self) -> tuple[tuple[int, int, float], ...]:
        """n-step Sarsa's moves ``(state, action, reward)`` whose updates wait, oldest first."""
        return tuple(self._buffer)

    @property
    def model(self) -> dict[tuple[int, int], tuple[float, int, bool]]:
        """Dyna's model: ``{(state, action): (reward, next_state, terminated)}`` (a copy), in
        the order the pairs entered it."""
        width = self.n_actions
        return {divmod(pair, width): self._model[pair] for pair in self._pairs}

    # -- acting ---------------------------------------------------------------------------

    def greedy_actions(self, state: int) -> tuple[int, ...]:
        """The actions with the highest Q value in ``state``."""
        return _best_actions(self.q[self._check_state(state)].tolist())

    def choose(self, state: int) -> Choice:
        """Pick an action ε-greedily; ties between equal Q values are broken at random.

        With every Q equal to zero a first-index argmax would always go up, so random
        tie-breaking is what lets a fresh agent leave its corner.
        """
        return self._choose(self._check_state(state))

    def _choose(self, state: int) -> Choice:
        """``choose`` for a state already checked (the simulation's own calls)."""
        # Plain floats: comparing four Python floats is much cheaper than numpy calls on a
        # four-element row, and gives the same greedy set.
        row = self.q[state].tolist()
        best = max(row)
        if row.count(best) == 1:  # as _best_actions, written out: this runs every step
            greedy = (row.index(best),)
        else:
            greedy = tuple(action for action, value in enumerate(row) if value == best)
        streams = self.streams
        roll = streams.choices.random()
        explored = roll < self.epsilon
        if explored:
            action = streams.choices.below(self.n_actions)
        elif len(greedy) == 1:
            action = greedy[0]
        else:
            action = greedy[streams.ties.below(len(greedy))]
        return make_record(
            Choice,
            {
                "state": state,
                "action": action,
                "explored": explored,
                "roll": roll,
                "epsilon": self.epsilon,
                "q_values": tuple(row),
                "greedy": greedy,
                "manual": False,
            },
        )

    def manual_choice(self, state: int, action: int) -> Choice:
        """The record of an action a person chose in ``state`` (no random number is drawn)."""
        state, action = self._check_state(state), self._check_action(action)
        row = self.q[state].tolist()
        return make_record(
            Choice,
            {
                "state": state,
                "action": action,
                "explored": False,
                "roll": math.nan,
                "epsilon": self.epsilon,
                "q_values": tuple(row),
                "greedy": _best_actions(row),
                "manual": True,
            },
        )

    # -- learning -------------------------------------------------------------------------

    def step_size(self, state: int, action: int) -> float:
        """The α the next update of Q(state, action) will use."""
        if self.alpha_exponent is None:
            return self.alpha
        return 1.0 / float(self.visits.item(state, action) + 1) ** self.alpha_exponent

    def expected_value(self, state: int) -> float:
        """The value of ``state`` under the current ε-greedy policy (Expected Sarsa's target)."""
        return epsilon_greedy_value(self.q[state].tolist(), self.epsilon)

    def update(
        self,
        state: int,
        action: int,
        reward: float,
        next_state: int,
        terminated: bool,
        next_action: int | None = None,
    ) -> Update:
        """Learn from one transition and return the arithmetic.

        For the rules that make exactly one update per move: all but n-step Sarsa, whose
        moves wait for n more (use :meth:`learn`, which returns every update a move causes).

        Parameters
        ----------
        state, action : int
            The pair being updated.
        reward : float
            What the move earned.
        next_state : int
            Where it led.
        terminated : bool
            Whether ``next_state`` ends the episode: then the target is the reward alone.
            A truncated episode is not terminated, so its last update still bootstraps.
        next_action : int, optional
            The action a Sarsa rule will take in ``next_state``; required by them unless
            terminated.

        Raises
        ------
        ValueError
            If a state or action is out of range, the reward is not finite, a Sarsa rule has
            no ``next_action``, or the rule is n-step Sarsa.
        """
        if self.method == "n-step-sarsa":
            raise ValueError(
                "n-step-sarsa makes no update or several per move (each waits for n more "
                "rewards): use learner.learn(...), which returns them all"
            )
        updates = self.learn(state, action, reward, next_state, terminated, False, next_action)
        return updates[0]

    def learn(
        self,
        state: int,
        action: int,
        reward: float,
        next_state: int,
        terminated: bool,
        truncated: bool = False,
        next_action: int | None = None,
    ) -> tuple[Update, ...]:
        """Learn from one move by this learner's rule and return every update it made.

        One update for the one-step rules, Sarsa(λ) and Dyna (whose planning is on the
        update's ``planning``); for n-step Sarsa none until n moves wait, then one per move,
        and at the episode's end (``terminated`` or ``truncated``) one for each move still
        waiting, with the shortened returns.

        Parameters
        ----------
        state, action, reward, next_state, terminated, next_action
            As for :meth:`update`.
        truncated : bool
            The episode was cut off after this move by a time limit: Sarsa(λ)'s traces and
            n-step Sarsa's waiting moves are applied (still bootstrapping from Q(s', a')) and
            then dropped, as at a terminal move.

        Raises
        ------
        ValueError
            As for :meth:`update` (but any rule is accepted).
        """
        state = self._check_state(state)
        next_state = self._check_state(next_state)
        action = self._check_action(action)
        reward = checks.finite("reward", reward)
        terminated, truncated = bool(terminated), bool(truncated)
        if self.chooses_next and not terminated:
            if next_action is None:
                raise ValueError(f"{self.method} bootstraps from Q(s', a'): pass next_action")
            next_action = self._check_action(next_action)
        if self._one_step:
            return (self._update(state, action, reward, next_state, terminated, next_action),)
        ends = terminated or truncated
        return self._learn(state, action, reward, next_state, terminated, ends, next_action)[0]

    def _update(
        self,
        state: int,
        action: int,
        reward: float,
        next_state: int,
        terminated: bool,
        next_action: int | None,
    ) -> Update:
        """One one-step update for arguments already checked (the simulation's own calls;
        Dyna's real update)."""
        # Single entries are read with ``.item`` (a Python float) and rows with ``.tolist``:
        # numpy's per-call overhead dwarfs the arithmetic on a handful of numbers.
        visits = self.visits.item(state, action)
        if self.alpha_exponent is None:
            alpha = self.alpha
        else:
            alpha = 1.0 / float(visits + 1) ** self.alpha_exponent
        table = None
        if self.method == "double-q":
            table = "A" if self.streams.coin.random() < 0.5 else "B"
            learn, judge = (self.q_a, self.q_b) if table == "A" else (self.q_b, self.q_a)
            old_q = learn.item(state, action)
            candidates = _best_actions(learn[next_state].tolist())
            pick = 0 if len(candidates) == 1 else self.streams.ties.below(len(candidates))
            next_value = judge.item(next_state, candidates[pick])
        else:
            learn = self.q
            old_q = learn.item(state, action)
            if self._max_target:
                next_value = max(self.q[next_state].tolist())
            elif self.method == "sarsa":
                next_value = 0.0 if terminated else self.q.item(next_state, next_action)
            else:
                next_value = self.expected_value(next_state)

        target = reward + self.gamma * next_value * (1.0 - terminated)
        td_error = target - old_q
        new_q = old_q + alpha * td_error
        learn[state, action] = new_q
        if self.method == "double-q":
            self.q[state, action] = 0.5 * (
                self.q_a.item(state, action) + self.q_b.item(state, action)
            )
        self.visits[state, action] = visits + 1
        return make_record(
            Update,
            {
                "state": state,
                "action": action,
                "reward": reward,
                "next_state": next_state,
                "terminated": terminated,
                "alpha": alpha,
                "gamma": self.gamma,
                "old_q": old_q,
                "next_value": next_value,
                "target": target,
                "td_error": td_error,
                "new_q": new_q,
                "method": self.method,
                "next_action": next_action if self.method == "sarsa" else None,
                "table": table,
            },
        )

    def _learn(
        self,
        state: int,
        action: int,
        reward: float,
        next_state: int,
        terminated: bool,
        ends: bool,
        next_action: int | None,
    ) -> tuple[tuple[Update, ...], tuple]:
        """A rule beyond one step learns from one move (arguments already checked).

        ``ends`` says that the move ended the episode (terminated or truncated). Returns the
        updates made and what :meth:`_unlearn` needs to take the move back exactly: a few
        references, and for Sarsa(λ) the old Q of the pairs it moved (one per trace).
        """
        if self.method == "n-step-sarsa":
            return self._learn_n_step(
                state, action, reward, next_state, terminated, ends, next_action
            )
        if self.method == "sarsa-lambda":
            return self._learn_lambda(
                state, action, reward, next_state, terminated, ends, next_action
            )
        return self._learn_dyna(state, action, reward, next_state, terminated)

    def _learn_n_step(self, state, action, reward, next_state, terminated, ends, next_action):
        buffer = self._buffer
        undo = (tuple(buffer), self._n_in_force)
        if not buffer:
            self._n_in_force = self.n_step  # nothing waits: a changed n applies from here
        buffer.append((state, action, reward))
        updates = []
        if ends:
            while buffer:
                updates.append(self._n_step_update(next_state, terminated, next_action))
        elif len(buffer) >= self._n_in_force:
            updates.append(self._n_step_update(next_state, terminated, next_action))
        return tuple(updates), undo

    def _n_step_update(self, next_state: int, terminated: bool, next_action: int | None) -> Update:
        """Update the oldest waiting move toward the return of the rewards after it, from all
        the moves in the buffer, bootstrapping from Q(s', a') unless the episode terminated."""
        buffer, gamma = self._buffer, self.gamma
        state, action, first = buffer.popleft()
        rewards = (first, *(entry[2] for entry in buffer))
        horizon = len(rewards)
        discounted = first  # R1 + γ R2 + γ² R3 + ...; exactly R1 with one reward
        for power, later in enumerate(rewards[1:], start=1):
            discounted += gamma**power * later
        next_value = 0.0 if terminated else self.q.item(next_state, next_action)
        target = discounted + gamma**horizon * next_value * (1.0 - terminated)
        old_q = self.q.item(state, action)
        td_error = target - old_q
        new_q = old_q + self.alpha * td_error
        self.q[state, action] = new_q
        self.visits[state, action] += 1
        return self._record(
            (state, action, discounted, next_state, terminated),
            (old_q, next_value, target, td_error, new_q),
            next_action,
            horizon=horizon,
            rewards=rewards,
        )

    def _record(self, move: tuple, values: tuple, next_action, **more) -> Update:
        """The :class:`Update` of a rule beyond one step: ``move`` is ``(state, action, reward,
        next_state, terminated)``, ``values`` is ``(old_q, next_value, target, td_error,
        new_q)``, ``more`` the fields of the rule. (``_update`` writes the one-step rules'
        record out in full: it runs at every step, and a call costs as much as the record.)"""
        state, action, reward, next_state, terminated = move
        old_q, next_value, target, td_error, new_q = values
        fields = {
            "state": state,
            "action": action,
            "reward": reward,
            "next_state": next_state,
            "terminated": terminated,
            "alpha": self.alpha,
            "gamma": self.gamma,
            "old_q": old_q,
            "next_value": next_value,
            "target": target,
            "td_error": td_error,
            "new_q": new_q,
            "method": self.method,
            "next_action": None if terminated else next_action,
            "table": None,
            "horizon": 1,
            "rewards": None,
            "pairs_updated": 1,
            "largest_trace": None,
            "planning": None,
        }
        fields.update(more)
        return make_record(Update, fields)

    def _learn_lambda(self, state, action, reward, next_state, terminated, ends, next_action):
        q, alpha, gamma = self.q, self.alpha, self.gamma
        old_q = q.item(state, action)
        next_value = 0.0 if terminated else q.item(next_state, next_action)
        target = reward + gamma * next_value * (1.0 - terminated)
        td_error = target - old_q
        before = self._traces
        traces = before.copy()
        traces[state * self.n_actions + action] = 1.0  # replacing: back to 1, not 1 more
        flat = q.reshape(-1)  # a view: writing it writes Q
        step = alpha * td_error  # α δ, then times each trace: α δ · 1 is α δ exactly
        decay = gamma * self.lam
        olds = []
        kept = {}
        for pair, trace in traces.items():
            old = flat.item(pair)
            olds.append(old)
            flat[pair] = old + step * trace
            if not ends:
                faded = trace * decay
                if faded >= TRACE_CUTOFF:
                    kept[pair] = faded
        self._traces = kept
        self.visits[state, action] += 1
        update = self._record(
            (state, action, reward, next_state, terminated),
            (old_q, next_value, target, td_error, q.item(state, action)),
            next_action,
            pairs_updated=len(traces),
            # With replacing traces the pair just taken has 1 and every other pair a power
            # of γλ, never more.
            largest_trace=1.0,
        )
        return (update,), (before, tuple(traces), tuple(olds))

    def _learn_dyna(self, state, action, reward, next_state, terminated):
        update = self._update(state, action, reward, next_state, terminated, None)
        width = self.n_actions
        pair = state * width + action
        model = self._model
        known = model.get(pair)
        undo = (known, len(self._pairs), self._last_tried.get(pair), self._clock)
        if known is None:
            if self._bonus:
                # Dyna-Q+ plans from every action of a state it has seen; those never tried
                # are modelled as staying put for nothing (the book's Figure 8.4).
                for other in range(width):
                    candidate = state * width + other
                    if candidate not in model:
                        self._pairs.append(candidate)
                        if other != action:
                            model[candidate] = (0.0, state, False)
                            self._last_tried[candidate] = 0
            else:
                self._pairs.append(pair)
        model[pair] = (reward, next_state, terminated)
        if self._bonus:
            self._clock += 1
            self._last_tried[pair] = self._clock
        # The record was made just now and nobody holds it yet: the planning joins it.
        update.__dict__["planning"] = self._plan()
        return (update,), undo

    def _plan(self) -> Planning:
        """``planning_steps`` one-step Q-learning updates from pairs drawn from the model."""
        if self.planning_steps == 0:
            return NO_PLANNING
        q, alpha, gamma, width = self.q, self.alpha, self.gamma, self.n_actions
        pairs, model = self._pairs, self._model
        count = len(pairs)
        draw = self.streams.planning.random
        bonus, kappa, clock, last_tried = self._bonus, self.kappa, self._clock, self._last_tried
        states, actions, olds = [], [], []
        largest, largest_at = 0.0, 0
        for index in range(self.planning_steps):
            pair = pairs[min(int(draw() * count), count - 1)]
            reward, next_state, terminated = model[pair]
            if bonus:
                reward = reward + kappa * math.sqrt(clock - last_tried[pair])
            state, action = divmod(pair, width)
            old = q.item(state, action)
            target = reward + gamma * max(q[next_state].tolist()) * (1.0 - terminated)
            new = old + alpha * (target - old)
            q[state, action] = new
            states.append(state)
            actions.append(action)
            olds.append(old)
            change = abs(new - old)
            if change > largest:
                largest, largest_at = change, index
        return make_record(
            Planning,
            {
                "states": tuple(states),
                "actions": tuple(actions),
                "old_q": tuple(olds),
                "largest_change": largest,
                "largest_at": largest_at,
            },
        )

    def _unlearn(self, updates: tuple[Update, ...], undo: tuple, drawn: dict[str, int]) -> None:
        """Take back one :meth:`_learn` (the latest not yet taken back) from its updates and
        its undo data, and add the random numbers it drew to ``drawn`` (by stream)."""
        q = self.q
        if self.method == "n-step-sarsa":
            for update in reversed(updates):
                q[update.state, update.action] = update.old_q
                self.visits[update.state, update.action] -= 1
            buffer, self._n_in_force = undo
            self._buffer = deque(buffer)
            return
        (update,) = updates
        if self.method == "sarsa-lambda":
            before, pairs, olds = undo
            flat = q.reshape(-1)
            for pair, old in zip(pairs, olds, strict=True):
                flat[pair] = old
            self.visits[update.state, update.action] -= 1
            self._traces = before
            return
        planning = update.planning
        for index in range(planning.updates - 1, -1, -1):  # the latest first
            q[planning.states[index], planning.actions[index]] = planning.old_q[index]
        drawn["planning"] += planning.updates
        self._undo_update(update, drawn)
        known, size, last_tried, self._clock = undo
        pair = update.state * self.n_actions + update.action
        if known is None:
            for added in self._pairs[size:]:
                del self._model[added]
                self._last_tried.pop(added, None)
            del self._pairs[size:]
        else:
            self._model[pair] = known
            if self._bonus:
                self._last_tried[pair] = last_tried

    def _undo_update(self, update: Update, drawn: dict[str, int]) -> None:
        """Take back ``update``, the latest update not yet taken back (``Simulation.back``),
        and add the random numbers it drew to ``drawn`` (by stream).

        The record holds the old value, so this restores Q bit for bit; Double Q's mean is
        recomputed from the two restored tables, as the update itself computed it.
        """
        state, action = update.state, update.action
        if update.table is None:
            self.q[state, action] = update.old_q
        else:
            learn = self.q_a if update.table == "A" else self.q_b
            learn[state, action] = update.old_q
            self.q[state, action] = 0.5 * (
                self.q_a.item(state, action) + self.q_b.item(state, action)
            )
            # The coin, and a tie-break if the table just restored had several best next
            # actions: it is again exactly what the update saw.
            drawn["coin"] += 1
            if len(_best_actions(learn[update.next_state].tolist())) > 1:
                drawn["ties"] += 1
        self.visits[state, action] -= 1

    @staticmethod
    def _count_draws(choice: Choice, drawn: dict[str, int]) -> None:
        """Add the random numbers ``choice`` drew to ``drawn``: the roll, then a random
        action if it explored or a tie-break if it exploited a tie (as ``_choose``)."""
        if choice.manual:
            return
        if choice.explored:
            drawn["choices"] += 2
        else:
            drawn["choices"] += 1
            if len(choice.greedy) > 1:
                drawn["ties"] += 1

    # -- validation -----------------------------------------------------------------------

    def _check_state(self, state: int) -> int:
        return checks.index("state", state, self.n_states)

    def _check_action(self, action: int) -> int:
        return checks.index("action", action, self.n_actions)

    def __repr__(self) -> str:
        return (
            f"<QLearner {self.method} alpha={self.alpha:g} gamma={self.gamma:g} "
            f"epsilon={self.epsilon:g} states={self.n_states}>"
        )


def _checked_table(name: str, table, shape: tuple[int, int]) -> np.ndarray:
    """``table`` as a float array of ``shape`` with finite entries, else a ``ValueError``."""
    if table is None:
        raise ValueError(f"{name} is missing: the learner needs a {shape[0]} x {shape[1]} table")
    try:
        array = np.asarray(table, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a {shape[0]} x {shape[1]} table of numbers") from None
    if array.shape != shape:
        raise ValueError(f"{name} has shape {array.shape}, the map needs {shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} holds non-finite numbers")
    return array
