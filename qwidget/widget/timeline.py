"""The timeline: going back through the latest steps exactly, and forward again.

How the past is shown. The engine undoes steps exactly (``Simulation.back``). To show step j
of the episode, the timeline really takes the simulation back there and keeps the records of
the steps it undid: the *future*. Going forward again replays them, ``step()`` for the
agent's steps and ``move(action)`` for a person's, which the engine makes bit for bit the
same as the first time (the random streams are wound back too); every replayed record is
checked against the kept one. So the grid, the panels, the trail, the log and the learning
curve show the past with the very code that shows the present, nothing is copied, and a
past step costs no memory beyond the engine's own undo history (``Simulation.undo_size``).

The future lasts only while nothing but the timeline changes the simulation. A step, a
move, a run, a new parameter, a map edit, a sweep, Train N or a reset from a past step
makes that past the present and drops the future, like typing after an editor's undo:
Step or Run from a past step goes on from it.

This module knows no widget library: :class:`Timeline` works on a ``Simulation`` alone.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..engine import checks
from ..engine.simulation import Simulation, StepRecord

__all__ = ["Span", "Timeline"]


@dataclass(frozen=True)
class Span:
    """Where the timeline can go, in the simulation's ``total_steps``.

    Attributes
    ----------
    first : int
        The earliest step it can show: the start of the episode being looked at, or as far
        back as the undo history reaches, or as far as Back went.
    now : int
        The step shown.
    last : int
        The latest step: ``now`` plus the steps of the kept future.
    """

    first: int
    now: int
    last: int

    @property
    def ahead(self) -> int:
        """Steps of the future kept (0 at the present)."""
        return self.last - self.now


class Timeline:
    """The steps a simulation went back over, kept to go forward through them again."""

    def __init__(self) -> None:
        self._future: list[StepRecord] = []  # the undone records, the next one last
        self._first = 0  # Span.first, fixed while a future is kept
        self._mark: tuple | None = None  # the simulation as the timeline left it

    # -- where it stands --------------------------------------------------------------------

    def span(self, sim: Simulation) -> Span:
        """The steps ``sim``'s timeline covers now (a future that no longer fits is dropped)."""
        self._check(sim)
        now = sim.total_steps
        if self._future:
            return Span(min(self._first, now), now, now + len(self._future))
        return Span(now - _reachable(sim), now, now)

    def drop(self) -> None:
        """Forget the future: the step shown is the present."""
        self._future.clear()
        self._mark = None

    # -- moving -----------------------------------------------------------------------------

    def check_back(self, sim: Simulation, steps: int) -> int:
        """``steps`` if ``sim`` can go back that far; else the engine's ``ValueError``."""
        steps = checks.positive_int("steps", steps)
        if steps > sim.undoable:
            sim.back(steps)  # raises the engine's error, saying how far back is possible
        return steps

    def back(self, sim: Simulation, steps: int = 1) -> None:
        """Go back ``steps`` steps exactly, keeping them to go forward again.

        Raises
        ------
        ValueError
            If ``steps`` is not a positive integer or reaches further back than the history
            (the engine's message); nothing changes then.
        """
        steps = self.check_back(sim, steps)
        span = self.span(sim)
        if not self._future:
            self._first = span.first
        for _ in range(steps):
            # With steps to undo, the log's newest entry is the newest of them: sweeps and
            # map edits, the only other things the log and the world record, clear the history.
            self._future.append(sim.last)
            sim.back(1)
        self._mark = _fingerprint(sim)

    def forward(self, sim: Simulation, steps: int = 1) -> int:
        """Replay up to ``steps`` steps of the future; return how many were replayed.

        A replayed step that differs from the kept one (it cannot, unless the simulation was
        changed behind the timeline's back) stays, as the present, and the rest is dropped.
        """
        self._check(sim)
        done = 0
        while done < steps and self._future:
            kept = self._future.pop()
            again = sim.move(kept.action) if kept.choice.manual else sim.step()
            done += 1
            if repr(again) != repr(kept):  # repr: a manual choice's roll is NaN, never ==
                self.drop()
                return done
        self._mark = _fingerprint(sim) if self._future else None
        return done

    def go_to(self, sim: Simulation, position: int) -> None:
        """Show the step at ``position`` (a ``total_steps`` inside :meth:`span`)."""
        span = self.span(sim)
        position = min(max(int(position), span.first), span.last)
        if position < span.now:
            self.back(sim, span.now - position)
        elif position > span.now:
            self.forward(sim, position - span.now)

    def _check(self, sim: Simulation) -> None:
        if self._future and _fingerprint(sim) != self._mark:
            self.drop()


def _reachable(sim: Simulation) -> int:
    """How many steps back the timeline reaches at the present: to the start of the current
    episode, or, right after an episode ended, of that one; never beyond the undo history."""
    steps = sim.step_in_episode
    last = sim.last
    if steps == 0 and isinstance(last, StepRecord) and last.done:
        steps = last.step
    return min(steps, sim.undoable)


def _fingerprint(sim: Simulation) -> tuple:
    """What changes when anything but the timeline acts on ``sim``: a step, a move, a reset,
    an edit or a sweep (counters, the newest record, the world, the history), or a new
    parameter (the learner's settings and ε)."""
    learner = sim.learner
    settings = tuple(sorted((k, repr(v)) for k, v in learner.config().items()))
    return (
        id(sim),
        id(sim.last),
        id(sim.world),
        sim.total_steps,
        sim.episode,
        sim.step_in_episode,
        sim.state,
        sim.undoable,
        learner.epsilon,
        settings,
    )
