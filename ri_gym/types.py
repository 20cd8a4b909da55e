"""Small immutable value types shared by the env, the planner and the benchmark."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class Belief(NamedTuple):
    """A Gaussian belief over the robot's position.

    Attributes:
        mean: Nominal position, shape ``(d,)`` [m].
        cov: Covariance, shape ``(d, d)``, symmetric positive definite [m^2].
    """

    mean: FloatArray
    cov: FloatArray

    @property
    def dim(self) -> int:
        """Dimension ``d`` of the configuration space."""
        return int(self.mean.shape[-1])
