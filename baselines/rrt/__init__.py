"""RI-RRT*: the rationally inattentive RRT* planner, its plans and path smoothing.

Concepts live in their own modules, as in OMPL: :mod:`~ri_gym.baselines.rrt.sampler`
(Generate), :mod:`~ri_gym.baselines.rrt.neighbors` (Nearest/Neighbor through a k-d tree),
:mod:`~ri_gym.baselines.rrt.tree` (parents, children, UpdateDes),
:mod:`~ri_gym.baselines.rrt.planner`
(the loop of Algorithm 1, branch and bound), :mod:`~ri_gym.baselines.rrt.smoothing`
(shortcuts) and :mod:`~ri_gym.baselines.rrt.plan` (plans and their JSON files). Edge costs
and edge validity come from :mod:`ri_gym.information` and :mod:`ri_gym.geometry`.

>>> from ri_gym.maps import load_map
>>> plan = plan_path(load_map("corridor_1d"), alpha=1.0, nodes=300, seed=0)
>>> plan.waypoints[0].mean.tolist() == load_map("corridor_1d").start.mean.tolist()
True
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ri_gym.baselines.rrt.plan import Plan, PlanError, load_plan, path_totals, save_plan
from ri_gym.baselines.rrt.planner import NoPlanFound, PlannerConfig, Progress, RIRRTStar
from ri_gym.baselines.rrt.smoothing import smooth_path, smooth_plan

__all__ = [
    "NoPlanFound",
    "Plan",
    "PlanError",
    "PlannerConfig",
    "Progress",
    "RIRRTStar",
    "load_plan",
    "path_totals",
    "plan_path",
    "save_plan",
    "smooth_path",
    "smooth_plan",
]


def plan_path(
    map_: Any,
    *,
    alpha: float = 0.1,
    nodes: int = 4000,
    seed: int | None = 0,
    smooth: bool = True,
    callback: Callable[[Progress], None] | None = None,
    **config: Any,
) -> Plan:
    """Plan on ``map_`` with RI-RRT*: the one-call entry point.

    Args:
        map_: A :class:`ri_gym.maps.Map`.
        alpha: Weight of one bit against one metre.
        nodes: Vertices to add to the tree (``PlannerConfig.max_nodes``).
        seed: Seed of the planner's ``np.random.Generator``.
        smooth: Return the best smoothed solution (``False``: the raw tree path).
        callback: Progress callback (see :meth:`RIRRTStar.solve`).
        **config: Further :class:`PlannerConfig` fields.

    Returns:
        The plan, with ``seed`` recorded.

    Raises:
        NoPlanFound: If the goal region was not reached within the budget.
        ValueError: On an invalid parameter.
    """
    try:
        cfg = PlannerConfig(alpha=alpha, max_nodes=nodes, smooth=smooth, **config)
    except TypeError as exc:  # an unknown keyword
        raise ValueError(f"invalid planner option: {exc}") from None
    planner = RIRRTStar(map_, cfg, np.random.default_rng(seed), seed=seed)
    return planner.solve(callback)
