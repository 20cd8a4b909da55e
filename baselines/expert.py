"""The RI-RRT* expert: plan once per map, then execute the plan in the env exactly.

The expert needs ``action_type="waypoint"``. It plans with
:func:`baselines.rrt.plan_path` on the env's map (with the env's ``W`` and ``alpha``),
caching plans by ``(map.fingerprint(), alpha, nodes, seed, smooth, options)``, and then
drives each move-and-sense edge ``(x_k, P_k) -> (x_k+1, P_k+1)``: waypoint actions towards
``x_k+1`` (at most one ``step_length`` each, exactly onto it on the last, partial step)
with a sense to ``P_k+1`` on arrival. Without noise the realised distance and bits are
the plan's (up to rounding): the env charges ``|u|`` per step, the partial steps add up to
the edge length, and the sense on arrival costs ``info_cost(P_k + L W, P_k+1)``.

With noise the belief mean follows the plan except for the measurement updates; the
expert keeps heading for the plan's absolute waypoints, and after the last one it keeps
re-targeting the last waypoint until the belief is in the goal region.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ri_gym.envs.belief import waypoint_move
from ri_gym.evaluation.policy import AgentView

__all__ = ["RIRRTExpert"]


class RIRRTExpert:
    """Follows an RI-RRT* plan with waypoint actions.

    Args:
        nodes: Tree vertices for the planner.
        seed: Planner seed.
        smooth: Shortcut the plan (recommended: raw plans sense needlessly).
        alpha: Weight of a bit; ``None`` uses the env's ``alpha``.
        cache: A dict to share plans between experts (default: one per expert).
        **planner_options: Further :class:`baselines.rrt.PlannerConfig` fields.
    """

    name = "expert"

    def __init__(
        self,
        nodes: int = 2000,
        seed: int = 0,
        smooth: bool = True,
        alpha: float | None = None,
        cache: dict[Any, Any] | None = None,
        **planner_options: Any,
    ) -> None:
        self.nodes = int(nodes)
        self.seed = seed
        self.smooth = smooth
        self.alpha = alpha
        self.cache: dict[Any, Any] = {} if cache is None else cache
        self.planner_options = planner_options
        self.plan: Any = None
        self._env: Any = None
        self._next = 1

    def plan_for(self, map_: Any, alpha: float) -> Any:
        """The (cached) plan for ``map_`` and ``alpha``.

        Raises:
            baselines.rrt.NoPlanFound: If the planner finds no plan within ``nodes``.
        """
        from baselines.rrt import plan_path

        key = (
            map_.fingerprint(),
            float(alpha),
            self.nodes,
            self.seed,
            self.smooth,
            tuple(sorted(self.planner_options.items())),
        )
        if key not in self.cache:
            self.cache[key] = plan_path(
                map_,
                alpha=alpha,
                nodes=self.nodes,
                seed=self.seed,
                smooth=self.smooth,
                **self.planner_options,
            )
        return self.cache[key]

    def reset(self, view: AgentView) -> None:
        """Plan (or fetch the cached plan) for this episode's map."""
        u = view
        if u.config.action_type != "waypoint":
            raise ValueError(
                f"the RI-RRT* expert needs action_type='waypoint', got {u.config.action_type!r}"
            )
        self._env = u
        alpha = u.alpha if self.alpha is None else float(self.alpha)
        self.plan = self.plan_for(u.map, alpha)
        self._next = 1

    def __call__(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """A waypoint action towards the next waypoint, sensing to its covariance."""
        if self._env is None:
            raise RuntimeError("call reset(view) before the first action")
        wps = self.plan.waypoints
        wp = wps[min(self._next, len(wps) - 1)]
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        _, arrives = waypoint_move(mean, np.asarray(wp.mean), self._env.step_length)
        if arrives and self._next < len(wps):
            self._next += 1
        return self._env.waypoint_action(wp.mean, wp.cov)
