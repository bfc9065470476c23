"""Predictions a student commits to before a lesson shows the result.

A lesson asks a multiple-choice question before the cell that answers it::

    choice = ...  # your letter here
    lessons.predict("walk-td-or-mc", choice)

``predict`` prints the question and its choices until a letter replaces ``...``, then records
the letter. The cells that follow run the experiment; ``reveal(name)`` then says whether the
prediction was right and why. A prediction can be changed by running the cell again, until the
reveal: after it, the first committed letter is the one that counts (the point is to commit
before seeing), and running ``predict`` again only says so.

Like the exercises' answers, the right letter lives here, not in the notebook, so a notebook's
stored outputs (which show the untouched ``...``) never give it away. Teachers add their own
questions with :func:`prediction`.
"""

from __future__ import annotations

import types
from dataclasses import dataclass, field

__all__ = ["PREDICTIONS", "Prediction", "predict", "prediction", "reveal"]

ASK = "✏️  Replace ... with the letter of your prediction, then run the cell again."
LOCKED = "🔒 Commit a prediction above first (run its cell with your letter); then run this one."


@dataclass(frozen=True)
class Prediction:
    """One multiple-choice question asked before its result is shown.

    Attributes
    ----------
    name : str
        The key the notebook passes to ``predict`` and ``reveal``.
    question : str
        What the student predicts.
    choices : tuple of (str, str)
        ``(letter, text)`` pairs, in the order shown.
    right : str
        The letter of the right choice.
    why : str
        Said at the reveal, right or wrong: the reason the result is what it is.
    builtin : bool
        True for the package's own questions, which cannot be replaced.
    """

    name: str
    question: str
    choices: tuple[tuple[str, str], ...]
    right: str = field(repr=False)
    why: str = field(repr=False)
    builtin: bool = False

    def text(self, letter: str) -> str:
        """The text of choice ``letter``."""
        return dict(self.choices)[letter]


_REGISTRY: dict[str, Prediction] = {}

#: Every question by name, read-only: register with :func:`prediction`.
PREDICTIONS = types.MappingProxyType(_REGISTRY)

# This kernel session's committed letters, and the questions already revealed.
_CHOSEN: dict[str, str] = {}
_REVEALED: set[str] = set()


def _build(name, question, choices, right, why, builtin) -> Prediction:
    for label, value in (("name", name), ("question", question), ("why", why)):
        if not isinstance(value, str) or not value.strip():
            raise ValueError(f"{label} must be a non-empty string, got {value!r}")
    if isinstance(choices, dict):
        choices = tuple(choices.items())
    try:
        pairs = tuple((str(letter).strip().lower(), str(text)) for letter, text in choices)
    except (TypeError, ValueError):
        raise ValueError(
            f"choices must be (letter, text) pairs or a dict of them, got {choices!r}"
        ) from None
    letters = [letter for letter, _ in pairs]
    if len(pairs) < 2 or len(set(letters)) != len(letters) or not all(letters):
        raise ValueError(f"choices need at least two distinct, non-empty letters, got {letters}")
    right = str(right).strip().lower()
    if right not in letters:
        raise ValueError(f"right must be one of the choices' letters {letters}, got {right!r}")
    return Prediction(name.strip(), question, pairs, right, why, builtin)


def prediction(name: str, question: str, choices, right: str, why: str) -> Prediction:
    """Register a multiple-choice prediction, so that ``predict`` and ``reveal`` work for it.

    Registering a name again replaces the earlier question of that name and forgets the
    letter committed to it, so a teacher's cell can be re-run. The package's own questions
    cannot be replaced.

    Parameters
    ----------
    name : str
        The key the notebook passes to ``predict`` and ``reveal``.
    question : str
        What to predict.
    choices : dict or sequence of (str, str)
        The letters and their texts, e.g. ``{"a": "faster", "b": "slower"}``.
    right : str
        The right letter.
    why : str
        The reason, said at the reveal.

    Returns
    -------
    Prediction
        The registered record (its repr shows no answer).

    Raises
    ------
    ValueError
        If a field is empty or malformed, ``right`` is not among the letters, or ``name`` is
        one of the package's own questions.

    Examples
    --------
    >>> from qwidget import lessons
    >>> _ = lessons.prediction(
    ...     "coin", "Will the coin land heads?", {"a": "yes", "b": "no"}, "a", "It is rigged."
    ... )
    >>> lessons.predict("coin", "a")
    📌 Recorded: (a) yes. Run the next cells, then reveal.
    >>> lessons.reveal("coin")
    ✅ You predicted (a) yes: right. It is rigged.
    """
    record = _build(name, question, choices, right, why, builtin=False)
    if record.name in _REGISTRY and _REGISTRY[record.name].builtin:
        raise ValueError(
            f"{record.name!r} is one of qwidget's own predictions; choose another name"
        )
    _REGISTRY[record.name] = record
    _forget(record.name)
    return record


def _add(name: str, question: str, choices, right: str, why: str) -> None:
    if name in _REGISTRY:
        raise ValueError(f"prediction {name!r} is defined twice")
    _REGISTRY[name] = _build(name, question, choices, right, why, builtin=True)


def _forget(name: str | None = None) -> None:
    """Forget the committed letters (of ``name``, or all): as if the kernel had restarted."""
    if name is None:
        _CHOSEN.clear()
        _REVEALED.clear()
    else:
        _CHOSEN.pop(name, None)
        _REVEALED.discard(name)


def _prediction(name: str) -> Prediction:
    if not isinstance(name, str) or name not in _REGISTRY:
        raise ValueError(
            f"unknown prediction {name!r}; the predictions are: {', '.join(_REGISTRY)}"
        )
    return _REGISTRY[name]


def predict(name: str, choice=...) -> None:
    """Show the question ``name``, or record the student's letter for it.

    Parameters
    ----------
    name : str
        The question's key.
    choice : str
        The student's letter; the placeholder ``...`` shows the question and its choices.

    Raises
    ------
    ValueError
        If there is no question ``name``, or ``choice`` is not one of its letters (the error
        lists them, and nothing is recorded).
    """
    record = _prediction(name)
    if choice is ...:
        print(record.question)
        for letter, text in record.choices:
            print(f"  ({letter}) {text}")
        print(ASK)
        return
    letters = [letter for letter, _ in record.choices]
    letter = str(choice).strip().lower()
    if letter not in letters:
        raise ValueError(f"choose one of {letters} for {name!r}, got {choice!r}")
    if record.name in _REVEALED:
        kept = _CHOSEN[record.name]
        print(f"📌 Already revealed: your prediction stays ({kept}) {record.text(kept)}.")
        return
    _CHOSEN[record.name] = letter
    print(f"📌 Recorded: ({letter}) {record.text(letter)}. Run the next cells, then reveal.")


def reveal(name: str) -> None:
    """Say whether the committed prediction for ``name`` was right, and why.

    It prints one verdict and returns nothing, so a cell shows the verdict alone; with no
    prediction committed in this session it only says to commit one first.

    Raises
    ------
    ValueError
        If there is no question ``name``.
    """
    record = _prediction(name)
    if record.name not in _CHOSEN:
        print(LOCKED)
        return
    _REVEALED.add(record.name)
    letter = _CHOSEN[record.name]
    if letter == record.right:
        print(f"✅ You predicted ({letter}) {record.text(letter)}: right. {record.why}")
        return
    right = record.right
    print(
        f"❌ You predicted ({letter}) {record.text(letter)}; it was ({right}) "
        f"{record.text(right)}. {record.why}"
    )


# -- The package's own questions, by lesson ---------------------------------------------------

# -- Lessons 0-5 ------------------------------------------------------------------------------

_add(
    "update-repeated-limit",
    "The agent makes the same move again and again: RIGHT from (0, 0) onto the empty cell "
    "(1, 0), reward -1 each time, with α = 0.1 and γ = 0.9. Nothing else is learned, so the "
    "arrows of (1, 0) stay 0. After many such updates, what does Q((0, 0), right) do?",
    {
        "a": "it goes back towards 0: the look-ahead is 0, so there is nothing to learn",
        "b": "it approaches the step reward, -1",
        "c": "it keeps falling without limit, towards -∞: every update adds another -1",
    },
    "b",
    "The target is the same every time, -1 + 0.9 × 0 = -1, and each update closes the "
    "fraction α of the gap between Q and that target. The gap shrinks by a factor 1 - α per "
    "update, so Q approaches -1 ever more slowly and never passes it; a larger α gets there "
    "faster, α = 1 in a single update.",
)
_add(
    "maze-first-success",
    "A fresh agent on the Maze (every Q = 0, α = 0.1, γ = 0.9) reaches the goal for the first "
    "time at the end of a long episode. Right after that episode, how many cells have an "
    "arrow whose Q is above 0, one that knows about the goal?",
    {
        "a": "one: the cell next to the goal",
        "b": "every cell of the route it walked",
        "c": "none: a single success is not enough",
    },
    "a",
    "Each move is updated once, right after it is made. Every move before the last was "
    "updated while nothing positive was known, with a look-ahead of 0 or less; only the last "
    "move's target held the goal's reward. The good news moves one cell further back each "
    "time a move into an already-positive cell is updated, in later episodes.",
)


# -- Lessons 6-9 ------------------------------------------------------------------------------


_add(
    "cliff-wander-or-settle",
    "On the Cliff preset, 100 agents learn with ε = 0.8 and 100 with ε = 0.05, for 300 "
    "episodes each. Which describes the result?",
    {
        "a": "ε = 0.05 earns more while learning, and knows the best action in more cells",
        "b": "ε = 0.05 earns more while learning; ε = 0.8 knows the best action in more cells",
        "c": "ε = 0.8 earns more while learning, and knows the best action in more cells",
        "d": "ε = 0.8 earns more while learning; ε = 0.05 knows the best action in more cells",
    },
    "b",
    "Beside a row of pits random moves are fatal, so the wanderers earn far less. But "
    "Q-learning's target takes max Q(s', ·) whatever the agent does next, so their random moves "
    "teach them the greedy values all over the grid, while the cautious agents hardly leave "
    "the first route they found.",
)
_add(
    "sarsa-cliff-route",
    "On CliffWalking, Sarsa learns for 500 episodes with ε = 0.1 (α = 0.5, γ = 1). Where "
    "does the greedy route of most of its runs go at the end?",
    {
        "a": "along the edge of the cliff, like Q-learning's",
        "b": "a safer route, away from the edge",
        "c": "nowhere: it never reaches the goal",
    },
    "b",
    "Sarsa's target uses the a' its ε-greedy policy really takes, so next to the cliff its "
    "values include the occasional random step over the edge; cells further up are worth "
    "more to it. Q-learning's max leaves its own exploration out and values the edge path "
    "as the optimal one it is. A few Sarsa tables, frozen in mid-correction, loop instead.",
)


# -- Lessons 11-16 ----------------------------------------------------------------------------

_add(
    "walk-td-or-mc",
    "On the random walk, both methods learn from the same 100 episodes with the same step size "
    "α = 0.1. Averaged over 100 runs, whose estimates are closer to the true values after "
    "those 100 episodes?",
    {
        "a": "TD(0)'s",
        "b": "Monte Carlo's: it uses the true returns, no guesses",
        "c": "neither: with the same episodes they end up equally close",
    },
    "a",
    "Monte Carlo's targets are unbiased but noisy: a return adds up every random step to the "
    "end. TD's targets lean on the neighbour's estimate, a guess, but vary far less; on this "
    "walk the lower variance wins at every step size of Sutton & Barto's Figure 6.2.",
)
_add(
    "dyna-third-episode",
    "On DynaMaze, Dyna-Q with 50 planning steps per real step and plain Q-learning (0 planning "
    "steps) start from the same seed. Roughly how long is the third episode of each?",
    {
        "a": "both take hundreds of steps: three episodes are too few to learn a maze",
        "b": "Dyna-Q's is close to the 14-step shortest route; Q-learning's takes hundreds",
        "c": "both are close to 14 steps: the first episode finds the goal",
    },
    "b",
    "The first episode finds the goal once. Q-learning then knows the value of one arrow next "
    "to it and needs an episode per step back; Dyna-Q replays its model of every pair it has "
    "seen 50 times per step, so the goal's value ripples along the whole route during the "
    "second episode.",
)
_add(
    "blocking-after-change",
    "BlockingMaze moves its wall after 1,000 steps: the old route is blocked and a new one "
    "opens on the other side. Which agent finds the new route sooner?",
    {
        "a": "Dyna-Q: its model plans the new route at once",
        "b": "Dyna-Q+: its bonus for pairs not tried for a long time sends it exploring",
        "c": "they find it at the same time: both plan with the same model",
    },
    "b",
    "Dyna-Q's model still holds the old transitions, and nothing tells it to doubt them until "
    "its greedy walk runs into the new wall; Dyna-Q+ adds κ√τ to pairs not tried for τ steps, "
    "so untried moves grow attractive and the agent goes to look.",
)
_add(
    "policy-iteration-rounds",
    "Policy iteration starts from the uniformly random policy on Simple (γ = 0.9): evaluate "
    "it exactly, make it greedy, and repeat until the policy stops changing. How many "
    "improvements change the policy?",
    {
        "a": "one: the first greedy policy is already optimal",
        "b": "about eight, one per move of the shortest route",
        "c": "hundreds, as many as value iteration needs sweeps",
    },
    "a",
    "Q^π of the random policy is poor in value but already ranks the moves right: everywhere "
    "on the open field, moving toward the goal is worth more than moving away, even under a "
    "random walk afterwards. One improvement changes every state at once; on maps with "
    "dangers (Cliff, Dangerous) the random policy's values mislead more and it takes a few.",
)
_add(
    "bridge-one-change",
    "BridgeGrid with γ = 0.9 and slip 0.2: the best plan walks one step back to the +1 and "
    "leaves the +10 across the bridge alone. Which single change makes crossing the best plan?",
    {
        "a": "γ = 0.99: the +10 then loses less to discounting",
        "b": "slip = 0: the walk then goes exactly where it is meant to",
        "c": "either change is enough",
        "d": "neither change is enough",
    },
    "b",
    "Each of the five bridge cells has a chasm of -100 on both sides, and with slip 0.2 every "
    "step falls in with probability 0.2: the walk across survives with 0.8⁵ ≈ 0.33, so its "
    "expected value is far below the +1's whatever γ is. Without slips the crossing is safe, "
    "and +10 six steps away beats +1 one step away at γ = 0.9.",
)
_add(
    "optimistic-first-episode",
    "On DynaMaze (every move pays 0, the goal +1, γ = 0.95) two greedy agents (ε = 0: they "
    "never explore at random) start from Q = 0 and from Q = +1 on every arrow, more than "
    "any arrow is really worth. Which one reaches the goal sooner in its first episode?",
    {
        "a": "the one that starts from 0: it has nothing wrong to unlearn",
        "b": "the optimistic one",
        "c": "neither ever reaches it: with ε = 0 nothing makes them explore",
    },
    "b",
    "Every move the optimistic agent makes lowers that arrow below +1 (its target is 0 + "
    "0.95 × at most 1), so the arrows it has not tried look better, and it tries them: "
    "exploration by optimism, systematic rather than random. The agent that starts from 0 "
    "sees every arrow tie at 0 and walks at random until it stumbles on the goal.",
)
