"""One seeded stream of uniform numbers per object, drawn from numpy in blocks.

Every random decision in the engine (the ε roll, a random action, a tie, a slip, Double Q's
coin) takes one uniform number from a :class:`UniformStream`. Because a block of doubles from a
``numpy.random.Generator`` is the same sequence as the doubles drawn one at a time, the readable
``Simulation.step`` and the fast ``Simulation.train`` consume the very same numbers and give
identical results.
"""

from __future__ import annotations

import numpy as np

__all__ = ["UniformStream"]


class UniformStream:
    """Uniform floats in [0, 1) from a seeded ``numpy.random.Generator``.

    Parameters
    ----------
    seed : int or None
        Seeds the generator; ``None`` draws fresh entropy.
    """

    BLOCK = 1024

    def __init__(self, seed: int | None = None) -> None:
        self.generator = np.random.default_rng(seed)
        self._refill()

    def _refill(self) -> None:
        self._block_state = self.generator.bit_generator.state
        self.buffer = self.generator.random(self.BLOCK).tolist()
        self.position = 0

    def random(self) -> float:
        """The next uniform number in [0, 1)."""
        if self.position == self.BLOCK:
            self._refill()
        value = self.buffer[self.position]
        self.position += 1
        return value

    def below(self, n: int) -> int:
        """A uniform integer in ``0..n-1``, taken from one uniform number."""
        return min(int(self.random() * n), n - 1)

    def get_state(self) -> dict:
        """A JSON-friendly snapshot that ``set_state`` restores exactly."""
        return {"generator": self._block_state, "position": self.position}

    def set_state(self, state: dict) -> None:
        """Restore a snapshot from ``get_state``.

        Raises
        ------
        ValueError
            If the snapshot is malformed.
        """
        try:
            position = int(state["position"])
            generator = np.random.default_rng()
            generator.bit_generator.state = state["generator"]
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"not a random-stream state: {error}") from None
        if not 0 <= position <= self.BLOCK:
            raise ValueError(f"random-stream position must be in 0..{self.BLOCK}, got {position}")
        self.generator = generator
        self._refill()
        self.position = position
