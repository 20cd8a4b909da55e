"""The env's standard normal draws, taken from its generator a block at a time.

A step needs a handful of normals (its sub-steps' noise and a measurement's), and one
call to ``Generator.standard_normal`` costs about as much as the rest of a step's random
work; :class:`NormalDraws` draws a block of rows at once and hands them out in order.

Exact, not approximate: numpy's ``Generator`` draws its normals one after the other from
its bit stream, whatever the shape of the call, so the rows are the numbers that drawing
them one call at a time gives, in the same order. The generator itself is then ahead of
those calls by the rows not yet handed out; :meth:`NormalDraws.sync` puts it back where
the one-call-at-a-time draws would have left it (it restores the state saved before the
block and redraws the rows handed out), and the env syncs whenever anything else may read
the generator (its ``np_random`` property, another kind of draw, pickling). So the same
seed gives the same episode, and the same generator state after it, as drawing each row
when it is needed.

>>> import numpy as np
>>> one_at_a_time = np.random.default_rng(3)
>>> rows = [one_at_a_time.standard_normal((2, 2)).tolist() for _ in range(3)]
>>> rng = np.random.default_rng(3)
>>> draws = NormalDraws(2)
>>> [draws.rows(rng, 2) for _ in range(3)] == rows
True
>>> draws.sync()
>>> rng.bit_generator.state == one_at_a_time.bit_generator.state
True
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["NormalDraws"]

#: Rows drawn per block.
BLOCK = 256


class NormalDraws:
    """Rows of ``dim`` standard normals from a generator, drawn ahead a block at a time.

    Args:
        dim: Normals per row.
        block: Rows per block (any request is served, also a longer one).
    """

    def __init__(self, dim: int, block: int = BLOCK) -> None:
        if block < 1:
            raise ValueError(f"block must be positive, got {block}")
        self.dim = dim
        self.block = block
        self._rng: np.random.Generator | None = None
        self._rows: list[list[float]] = []  # the current block
        self._next = 0  # rows of it handed out
        self._state: Mapping[str, Any] | None = None  # the generator's state before it

    def rows(self, rng: np.random.Generator, n: int) -> list[list[float]]:
        """The next ``n`` rows of ``rng`` (``rng.standard_normal((n, dim)).tolist()``).

        A generator other than the last one's starts afresh (the env's was replaced);
        the old one is left as it is.
        """
        if rng is not self._rng:
            self._rng, self._rows, self._next, self._state = rng, [], 0, None
        i, j = self._next, self._next + n
        if j <= len(self._rows):
            self._next = j
            return self._rows[i:j]
        out = self._rows[i:]  # the block's rest: the generator is now where it should be
        while len(out) < n:
            self._state = rng.bit_generator.state
            self._rows = rng.standard_normal((self.block, self.dim)).tolist()
            self._next = min(n - len(out), self.block)
            out += self._rows[: self._next]
        return out

    def sync(self) -> None:
        """Put the generator where drawing each row when handed out would have left it.

        The rows drawn ahead are dropped (the generator draws them again, the same).
        """
        rng, state = self._rng, self._state
        if rng is not None and state is not None and self._next < len(self._rows):
            rng.bit_generator.state = state
            if self._next:
                rng.standard_normal((self._next, self.dim))
        self._rows, self._next, self._state = [], 0, None
