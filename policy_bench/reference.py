"""``c_ref``, the reference cost of a map and alpha that SPC divides by.

``c_ref`` is the best plan known: RI-RRT*'s *planned* cost (smoothed, planner seed 0) at a
fixed budget, :func:`reference_nodes`, twice the expert's budget on the fixed maps of the
built-in ids (``Corridor1D``, ``DiagonalWall``, ``MultiObstacle``) and the expert's own
budget on maps drawn per episode (``RandomObstacles``) and on any other id or map. It is
cached per ``(map.fingerprint(), alpha, nodes)`` in the process. On the built-in scenarios it
is at or below every hand-built yardstick plan of ``docs/`` at the benchmark's alphas
(``tests/policy_bench/test_reference.py``). Where the planner finds no plan, ``c_ref`` is
``nan`` and the episode's SPC falls back to its arrival (the realised cost as reference).

``python benchmarks/reference_costs.py`` prints ``c_ref`` of every fixed-map built-in id at
the benchmark's alphas (the table of ``docs/benchmark.md``).
"""

from __future__ import annotations

import math
from typing import Any

from ri_gym.baselines.expert import expert_nodes
from ri_gym.evaluation.metrics import spc

__all__ = ["REFERENCE_NODES", "episode_spc", "reference_cost", "reference_nodes"]

#: RI-RRT* vertices of ``c_ref`` on the built-in ids with one fixed map (2x the expert's).
REFERENCE_NODES: dict[str, int] = {
    "ri_gym/Corridor1D-v0": 2 * expert_nodes("ri_gym/Corridor1D-v0"),
    "ri_gym/DiagonalWall-v0": 2 * expert_nodes("ri_gym/DiagonalWall-v0"),
    "ri_gym/MultiObstacle-v0": 2 * expert_nodes("ri_gym/MultiObstacle-v0"),
}

_CACHE: dict[tuple[str, float, int], float] = {}


def reference_nodes(env_id: str) -> int:
    """The planner budget of ``c_ref`` on ``env_id``'s maps."""
    return REFERENCE_NODES.get(env_id, expert_nodes(env_id))


def reference_cost(map_: Any, alpha: float, env_id: str) -> float:
    """``c_ref`` of ``map_`` at ``alpha``: RI-RRT*'s planned cost (``nan`` if no plan)."""
    from ri_gym.baselines.rrt import NoPlanFound, plan_path

    nodes = reference_nodes(env_id)
    key = (map_.fingerprint(), float(alpha), nodes)
    if key not in _CACHE:
        try:
            _CACHE[key] = float(plan_path(map_, alpha=float(alpha), nodes=nodes, seed=0).cost)
        except NoPlanFound:
            _CACHE[key] = math.nan
    return _CACHE[key]


def episode_spc(record: dict[str, Any], c_ref: float) -> float:
    """SPC of one episode record (its ``arrival`` and ``cost``) against ``c_ref``."""
    if not math.isfinite(c_ref):
        return float(bool(record["arrival"]))
    return spc(record["arrival"], record["cost"], c_ref)
