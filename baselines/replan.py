"""Closed-loop RI-RRT*: re-plan from the current belief after every measurement.

:class:`ReplanningExpert` is the strongest classical baseline of the benchmark. It starts
as the open-loop :class:`~ri_gym.baselines.expert.RIRRTExpert` (one plan from the map's start,
cached per map), executes it with waypoint actions, and after every step that sensed it
plans again with :func:`ri_gym.baselines.rrt.plan_path` from the belief it now holds: the map
with its start replaced by ``Belief(mean, cov)``
(``dataclasses.replace(map, start=...)``, validated like any map). When re-planning is
impossible -- the belief's chi^2 ellipse already touches an obstacle (``MapError``), or
no plan is found within the node budget (``NoPlanFound``) -- it keeps following the plan
it has. Re-planning time is spent inside the policy call, so it counts in
:attr:`ri_gym.evaluation.EpisodeResult.policy_seconds`.

Re-plans are seeded ``seed + 1, seed + 2, ...`` within an episode (the first plan uses
``seed``), so an episode's actions depend only on the env's reset seed, never on the
episodes run before it.

>>> import gymnasium as gym
>>> import ri_gym
>>> from ri_gym.evaluation import rollout
>>> env = gym.make("ri_gym/Corridor1D-v0", action_type="waypoint")
>>> policy = ReplanningExpert(nodes=300, replan_nodes=200)
>>> result = rollout(env, policy, seed=0)
>>> result.steps > 0 and policy.replans >= 0
True
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ri_gym.baselines.expert import RIRRTExpert
from ri_gym.evaluation.policy import AgentView
from ri_gym.maps import MapError
from ri_gym.types import Belief

__all__ = ["ReplanningExpert"]


class ReplanningExpert(RIRRTExpert):
    """RI-RRT* re-planned from the current belief after every measurement.

    Args:
        nodes: Tree vertices of the first plan (from the map's start).
        replan_nodes: Tree vertices of every re-plan (``None``: ``nodes``); a modest
            budget keeps the closed loop affordable.
        replan_iterations: Samples a re-plan may draw (``None``: ``2 * replan_nodes``).
            A belief close to an obstacle can reject nearly every sample; this bounds
            the time such a re-plan wastes (a sample budget, not a time limit, so the
            result never depends on the machine's speed).
        seed: Planner seed of the first plan; re-plan ``i`` of an episode uses
            ``seed + i``.
        smooth: Shortcut the plans.
        alpha: Weight of a bit; ``None`` uses the env's ``alpha``.
        cache: A dict to share first plans between experts.
        **planner_options: Further :class:`ri_gym.baselines.rrt.PlannerConfig` fields.

    Attributes:
        replans: Re-plans that succeeded in the current episode.
        failed_replans: Re-plans that found no plan (or an unsafe start) and kept the old
            plan.
    """

    name = "rrt-replan"

    def __init__(
        self,
        nodes: int = 2000,
        replan_nodes: int | None = None,
        replan_iterations: int | None = None,
        seed: int = 0,
        smooth: bool = True,
        alpha: float | None = None,
        cache: dict[Any, Any] | None = None,
        **planner_options: Any,
    ) -> None:
        super().__init__(nodes=nodes, seed=seed, smooth=smooth, alpha=alpha, cache=cache,
                         **planner_options)
        self.replan_nodes = self.nodes if replan_nodes is None else int(replan_nodes)
        if self.replan_nodes < 2:
            raise ValueError(f"replan_nodes must be >= 2, got {replan_nodes!r}")
        self.replan_iterations = (2 * self.replan_nodes if replan_iterations is None
                                  else int(replan_iterations))
        if self.replan_iterations < 1:
            raise ValueError(f"replan_iterations must be >= 1, got {replan_iterations!r}")
        self.replans = 0
        self.failed_replans = 0
        self._attempts = 0
        self._alpha = 0.0

    def reset(self, view: AgentView) -> None:
        """Plan from the map's start (cached per map), as the open-loop expert does."""
        super().reset(view)
        self._alpha = view.alpha if self.alpha is None else float(self.alpha)
        self.replans = self.failed_replans = self._attempts = 0

    def _replan(self, mean: np.ndarray, cov: np.ndarray) -> None:
        from ri_gym.baselines.rrt import NoPlanFound, plan_path

        self._attempts += 1
        try:
            here = dataclasses.replace(self._env.map, start=Belief(mean.copy(), cov.copy()))
            options = {**self.planner_options, "max_iterations": self.replan_iterations}
            plan = plan_path(here, alpha=self._alpha, nodes=self.replan_nodes,
                             seed=self.seed + self._attempts, smooth=self.smooth, **options)
        except (MapError, NoPlanFound):
            self.failed_replans += 1
            return
        self.plan = plan
        self._next = 1
        self.replans += 1

    def __call__(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """Re-plan if the last step sensed, then act as the open-loop expert."""
        if self._env is None:
            raise RuntimeError("call reset(view) before the first action")
        if info.get("sensed"):
            self._replan(np.asarray(info["belief_mean"], dtype=np.float64),
                         np.asarray(info["belief_cov"], dtype=np.float64))
        return super().__call__(obs, info)
