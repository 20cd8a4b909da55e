"""Scripted sensing heuristics: one route, four rules for when (and how hard) to sense.

Every heuristic drives the default discrete action space and follows the same route: at
each step it takes the heading whose end point has the lowest geodesic cost-to-go
(:meth:`ri_gym.evaluation.AgentView.geodesic_field`, a grid shortest path on the known map that
keeps away from walls where it can), skipping headings whose end or mid point is not
free. They differ only in *when* and *how much* they sense:

* :class:`NeverSense` -- never, except at the goal;
* :class:`AlwaysSense` -- every step, to the tightest level (by default);
* :class:`SenseEveryK` -- every ``k`` steps;
* :class:`ClearanceTriggered` -- when the predicted chi^2 clearance of the belief after the
  move (:meth:`ri_gym.geometry.CollisionChecker.mahalanobis_clearance`) falls below
  ``margin``, to the loosest level that restores it.

All of them sense at the goal: when the move lands the mean in the goal box and the
propagated covariance is not under ``P_max``, they sense to the loosest absolute level
(``f P_max``, ``f <= 1``), which reaches the goal region by construction.

>>> import gymnasium as gym
>>> import ri_gym
>>> from ri_gym.evaluation import rollout
>>> env = gym.make("ri_gym/DiagonalWall-v0", noise=False)
>>> result = rollout(env, ClearanceTriggered(), seed=0)
>>> result.success, result.collision
(True, False)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ri_gym.envs.belief import realisable_posterior
from ri_gym.evaluation.policy import AgentView
from ri_gym.information import propagate
from ri_gym.types import FloatArray

__all__ = [
    "AlwaysSense",
    "ClearanceTriggered",
    "NeverSense",
    "RouteHeuristic",
    "SenseEveryK",
    "heuristic_suite",
]


class RouteHeuristic:
    """Base class: follows the geodesic route; subclasses choose the sense level.

    Args:
        level: Sense-level index for en-route senses (``None``: the tightest absolute
            level of the env).
    """

    name = "route"

    def __init__(self, level: int | None = None) -> None:
        if level is not None and (isinstance(level, bool) or int(level) < 1):
            raise ValueError(f"level must be a sense-level index >= 1, got {level!r}")
        self.level = level
        self.env: Any = None
        self.steps = 0

    # ----------------------------------------------------------------- episode
    def reset(self, view: AgentView) -> None:
        """Read the map, the moves and the sense levels of this episode."""
        u = view
        if u.config.action_type != "discrete":
            raise ValueError(
                f"{type(self).__name__} drives discrete actions; the env has "
                f"action_type={u.config.action_type!r}"
            )
        self.env = u
        self.steps = 0
        self.field = u.geodesic_field()
        self.checker = u.map.checker
        self.goal = u.map.goal
        moves = u.moves()
        self.heading_ids = [k for k, m in enumerate(moves) if np.any(m != 0)]
        self.moves = np.array([moves[k] for k in self.heading_ids])
        self.lengths = np.linalg.norm(self.moves, axis=-1)
        factors = list(u.config.sense_levels)
        self.abs_levels = {1 + i: f for i, f in enumerate(factors)}
        self.tightest = 1 + int(np.argmin(factors))
        if self.level is not None and self.level >= u.n_levels:
            raise ValueError(f"level {self.level} >= the env's {u.n_levels} sense levels")

    # ------------------------------------------------------------------ acting
    def _heading(self, mean: FloatArray) -> int:
        ends = mean + self.moves
        mids = mean + 0.5 * self.moves
        ok = np.asarray(self.checker.points_free(ends)) & np.asarray(self.checker.points_free(mids))
        centre = self.goal.center
        best, best_score = 0, np.inf
        for k in range(len(ends)):
            if not ok[k]:
                continue
            score = self.field.value(ends[k]) + 1e-3 * float(np.linalg.norm(ends[k] - centre))
            if score < best_score:
                best, best_score = k, score
        return best

    def _goal_level(self, x1: FloatArray) -> int:
        """The loosest absolute level whose posterior meets the goal at ``x1``.

        That is the loosest level of all for the paper's goal; a confident goal
        (``goal_confidence``) in a small box may need a tighter one.
        """
        P_max = self.goal.P_max
        for level in sorted(self.abs_levels, key=lambda k: -self.abs_levels[k]):
            if self.goal.contains(x1, self.abs_levels[level] * P_max):
                return level
        return self.tightest

    def sense_level(self, mean: FloatArray, cov: FloatArray) -> int:
        """The en-route sense level for the belief after the move (0: don't sense)."""
        return 0

    def _en_route_level(self) -> int:
        return self.tightest if self.level is None else int(self.level)

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        """The discrete action: the route's heading and this heuristic's sense level."""
        if self.env is None:
            raise RuntimeError("call reset(view) before the first action")
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        cov = np.asarray(info["belief_cov"], dtype=np.float64)
        k = self._heading(mean)
        x1 = mean + self.moves[k]
        P1 = propagate(cov, self.lengths[k], self.env.W)
        lo, hi = self.goal.target_box  # with goal_confidence, deep enough in the box
        if self.goal.contains(x1, P1):
            level = 0
        elif bool(np.all((x1 >= lo) & (x1 <= hi))):
            level = self._goal_level(x1)
        else:
            level = self.sense_level(x1, P1)
        self.steps += 1
        return self.env.discrete_action(self.heading_ids[k], level)


class NeverSense(RouteHeuristic):
    """Never sense on the way; sense only at the goal."""

    name = "never"


class AlwaysSense(RouteHeuristic):
    """Sense at every step (to the tightest absolute level unless ``level`` is given)."""

    name = "always"

    def sense_level(self, mean: FloatArray, cov: FloatArray) -> int:
        """Always the en-route level."""
        return self._en_route_level()


class SenseEveryK(RouteHeuristic):
    """Sense every ``k`` steps.

    Args:
        k: Period in steps, ``>= 1``.
        level: Sense-level index (``None``: the tightest absolute level).
    """

    name = "every_k"

    def __init__(self, k: int = 5, level: int | None = None) -> None:
        super().__init__(level)
        if isinstance(k, bool) or int(k) < 1:
            raise ValueError(f"k must be an integer >= 1, got {k!r}")
        self.k = int(k)
        self.name = f"every_{self.k}"

    def sense_level(self, mean: FloatArray, cov: FloatArray) -> int:
        """The en-route level on every ``k``-th step."""
        return self._en_route_level() if (self.steps + 1) % self.k == 0 else 0


class ClearanceTriggered(RouteHeuristic):
    """Sense when the predicted chi^2 clearance falls below ``margin``.

    Args:
        margin: Clearance (units of the chi^2 radius; 1 = the ellipse touches) below
            which to sense, ``> 1`` to leave room for the next move.
        level: Fixed sense-level index; ``None`` picks the loosest absolute level whose
            posterior has clearance ``>= margin`` (the tightest if none has).
    """

    name = "clearance"

    def __init__(self, margin: float = 2.0, level: int | None = None) -> None:
        super().__init__(level)
        if not float(margin) > 0:
            raise ValueError(f"margin must be > 0, got {margin!r}")
        self.margin = float(margin)

    def sense_level(self, mean: FloatArray, cov: FloatArray) -> int:
        """0 while the clearance is at least ``margin``; otherwise a level restoring it."""
        if float(self.checker.mahalanobis_clearance(mean, cov)) >= self.margin:
            return 0
        if self.level is not None:
            return int(self.level)
        P_max = self.goal.P_max
        for idx, f in sorted(self.abs_levels.items(), key=lambda kv: -kv[1]):
            post = realisable_posterior(cov, f * P_max)
            if float(self.checker.mahalanobis_clearance(mean, post)) >= self.margin:
                return idx
        return self.tightest


def heuristic_suite() -> dict[str, RouteHeuristic]:
    """One instance of each heuristic with its default parameters, by name."""
    policies: list[RouteHeuristic] = [
        NeverSense(),
        AlwaysSense(),
        SenseEveryK(5),
        ClearanceTriggered(),
    ]
    return {p.name: p for p in policies}
