"""The records of how the learner chose and learned: :class:`Choice`, :class:`Update`,
:class:`Planning`.

Each is a small frozen dataclass holding every number involved in one choice, one update or one
round of planning, so the widget's panels, the log and the lessons can show the arithmetic
instead of re-doing it. ``make_record`` builds them without a dataclass ``__init__``, for the
hot path of ``step()``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .world import Action

__all__ = ["Choice", "NO_PLANNING", "Planning", "Update", "make_record"]

_new_object = object.__new__
_set_attribute = object.__setattr__


def make_record(cls: type, fields: dict):
    """A frozen dataclass record built from a dict holding every one of its fields.

    The same object ``cls(**fields)`` would give (fields, equality, repr, immutability), at a
    fraction of the cost: a frozen dataclass's ``__init__`` sets each field through
    ``object.__setattr__``, which makes a 15-field record cost microseconds, and ``step()``
    builds three records per move. Only for records without checks to run: ``fields`` must
    name every field, but for fields with a plain default (no ``default_factory``), which a
    record then reads from its class, as it would the default (``StepRecord.previous_update``
    and the rules' own fields of ``Update``, left out by the steps that do not use them).
    """
    record = _new_object(cls)
    _set_attribute(record, "__dict__", fields)
    return record


@dataclass(frozen=True)
class Choice:
    """How one action was chosen.

    Attributes
    ----------
    state : int
        Where the choice was made.
    action : int
        The action chosen.
    explored : bool
        True when the roll fell below ε and the action was drawn at random.
    roll : float
        The uniform number in [0, 1) compared with ε.
    epsilon : float
        The ε in force.
    q_values : tuple of float
        Q(state, ·) as the learner saw it, in action order.
    greedy : tuple of int
        The actions sharing the highest Q value (more than one is a tie).
    manual : bool
        True when a person chose the action (``Simulation.move``): no roll was made, ``roll``
        is NaN and ``explored`` is False.
    """

    state: int
    action: int
    explored: bool
    roll: float
    epsilon: float
    q_values: tuple[float, ...]
    greedy: tuple[int, ...]
    manual: bool = False

    @property
    def tie(self) -> bool:
        """Whether several actions shared the best Q value (broken at random)."""
        return len(self.greedy) > 1

    def describe(self) -> str:
        """The choice in one line, e.g. ``roll 0.72 ≥ ε 0.30 → exploit: RIGHT``."""
        name = Action(self.action).name
        if self.manual:
            best = "a best action" if self.action in self.greedy else "not a best action"
            return f"your move: {name} ({best}; ε does not apply)"
        if self.explored:
            return f"roll {self.roll:.2f} < ε {self.epsilon:.2f} → explore: random {name}"
        tie = ""
        if self.tie:
            tied = ", ".join(Action(a).name for a in self.greedy)
            tie = f" (tie between {tied}, broken at random)"
        return f"roll {self.roll:.2f} ≥ ε {self.epsilon:.2f} → exploit: {name}{tie}"


@dataclass(frozen=True)
class Planning:
    """Dyna's planning after one real step: simulated one-step Q-learning updates.

    Each planning update drew a pair ``(states[i], actions[i])`` from the model and moved its
    Q from ``old_q[i]`` toward ``r + γ max Q(s', ·)`` of the modelled outcome (Dyna-Q+ adds
    ``κ √τ`` to ``r``). The pairs are in the order planned and may repeat.

    Attributes
    ----------
    states, actions : tuple of int
        The pairs planned from (what the widget flashes).
    old_q : tuple of float
        Each pair's Q before its planning update (how ``Simulation.back`` restores them).
    largest_change : float
        The largest ``|new Q - old Q|`` of the updates (0 with none).
    largest_at : int
        Which update made it (its index in ``states``), or -1 with none.
    """

    states: tuple[int, ...]
    actions: tuple[int, ...]
    old_q: tuple[float, ...]
    largest_change: float
    largest_at: int

    @property
    def updates(self) -> int:
        """How many planning updates were made."""
        return len(self.states)

    @property
    def pairs(self) -> tuple[tuple[int, int], ...]:
        """The ``(state, action)`` pairs planned from, in order."""
        return tuple(zip(self.states, self.actions, strict=True))

    def describe(self) -> str:
        """E.g. ``50 planning updates, largest change 0.800 (state 12 RIGHT)``."""
        if not self.states:
            return "no planning updates"
        plural = "s" if len(self.states) != 1 else ""
        at = self.largest_at
        where = f"state {self.states[at]} {Action(self.actions[at]).name}"
        return (
            f"{len(self.states)} planning update{plural}, largest change "
            f"{self.largest_change:.3f} ({where})"
        )


#: What a Dyna learner with ``planning_steps=0`` plans.
NO_PLANNING = Planning(states=(), actions=(), old_q=(), largest_change=0.0, largest_at=-1)


@dataclass(frozen=True)
class Update:
    """One temporal-difference update of Q(s, a), with every number of its arithmetic.

    ``target = reward + gamma ** horizon * next_value * (1 - terminated)`` and
    ``new_q = old_q + alpha * (target - old_q)``; ``horizon`` is 1 but for n-step Sarsa.

    Attributes
    ----------
    state, action, reward, next_state, terminated
        The transition learned from. For n-step Sarsa, the pair updated (taken ``horizon``
        steps before ``next_state`` was reached), the discounted sum of the rewards since
        (see ``rewards``), and whether the return ended in a terminal state.
    alpha, gamma : float
        The step size used (after any decay) and the discount.
    old_q : float
        Q(s, a) before the update.
    next_value : float
        The estimate of the future from s': max Q(s', a') for Q-learning and Dyna's real
        update, Q(s', a') for the Sarsa rules, the ε-greedy expectation for Expected Sarsa,
        the other table's value of the first table's best action for Double Q-learning.
        Counted only when not terminated.
    target : float
        The TD target (for n-step Sarsa, the n-step return).
    td_error : float
        ``target - old_q``, the surprise (Sarsa(λ)'s δ).
    new_q : float
        Q(s, a) after the update.
    method : str
        The update rule.
    next_action : int or None
        The a' that a Sarsa rule bootstrapped from.
    table : str or None
        For Double Q-learning, the table that was updated ("A" or "B").
    horizon : int
        How many rewards the target sums before it bootstraps: n for n-step Sarsa (fewer for
        the shortened returns at an episode's end), 1 for every other rule.
    rewards : tuple of float or None
        n-step Sarsa: the ``horizon`` rewards, in order, that ``reward`` sums as
        ``rewards[0] + γ rewards[1] + γ² rewards[2] + ...``; None for the other rules.
    pairs_updated : int
        How many pairs the update moved: Sarsa(λ) moves every pair with a trace by
        ``α δ z``; 1 for the other rules.
    largest_trace : float or None
        Sarsa(λ): the largest eligibility the update used (the pair just taken has 1 with
        replacing traces); None for the other rules.
    planning : Planning or None
        Dyna: the planning updates that followed the real update; None for the other rules.
    """

    state: int
    action: int
    reward: float
    next_state: int
    terminated: bool
    alpha: float
    gamma: float
    old_q: float
    next_value: float
    target: float
    td_error: float
    new_q: float
    method: str = "q-learning"
    next_action: int | None = None
    table: str | None = None
    # The one-step rules' records leave these at their defaults (``make_record`` then reads
    # them from the class), so their records cost what they did.
    horizon: int = 1
    rewards: tuple[float, ...] | None = None
    pairs_updated: int = 1
    largest_trace: float | None = None
    planning: Planning | None = None

    @property
    def max_next_q(self) -> float:
        """Alias of ``next_value``, named as the Q-learning panel labels it."""
        return self.next_value

    def describe(self) -> str:
        """The update with its numbers filled in, on one line.

        A negative number that is multiplied or subtracted is put in parentheses, so
        subtracting an old Q of -0.1 reads ``- (-0.100)``, never ``- -0.100``.
        """
        if self.terminated:
            future = "0 (terminal)"
        else:
            discount = f"{self.gamma:g}" if self.horizon == 1 else f"{self.gamma:g}^{self.horizon}"
            future = f"{discount} × {_operand(self.next_value)}"
        reward = f"{self.reward:g}"
        if self.horizon > 1:
            reward = f"{self.reward:.3f} (the discounted sum of {self.horizon} rewards)"
        text = (
            f"Q ← {self.old_q:.3f} + {self.alpha:g} × [{reward} + {future} - "
            f"{_operand(self.old_q)}] = {self.new_q:.3f}"
        )
        if self.largest_trace is not None:
            plural = "s" if self.pairs_updated != 1 else ""
            text += (
                f"; δ = {self.td_error:.3f} applied to {self.pairs_updated} pair{plural} "
                f"(largest trace {self.largest_trace:g})"
            )
        if self.planning is not None:
            text += f"; then {self.planning.describe()}"
        return text


def _operand(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals, in parentheses when it shows a minus sign.

    For a number that follows an operator: ``0.9 × (-1.412)`` and ``- (-0.100)`` read as
    arithmetic, where ``0.9 × -1.412`` and ``- -0.100`` look like typing errors.
    """
    text = f"{value:.{digits}f}"
    return f"({text})" if text.startswith("-") else text
