"""``c_ref``, the reference cost of a map and alpha that SPC divides by.

``c_ref`` is the best plan known: RI-RRT*'s *planned* cost (smoothed, planner seed 0) at
fixed budgets. On the fixed maps of the built-in ids (``Corridor1D``, ``DiagonalWall``,
``MultiObstacle``) the planner runs at the expert's budget and at twice it
(:func:`reference_nodes` is the larger), at every alpha of :data:`REFERENCE_ALPHAS` as well
as the one asked for: a plan made for one alpha is a valid plan at any other, so ``c_ref``
is the cheapest of them re-costed at the alpha asked for (``distance + alpha * bits``). It is
never above the expert's own plan. On maps drawn per episode
(``RandomObstacles``) and any other id or map, it is the plan at the expert's own budget and
that alpha. The plans are for the paper's goal also when an episode runs with
``goal_confidence``: ``c_ref`` is one yardstick per map and alpha, so SPC compares policies
whatever goal they stop at. Plans are cached per ``(map.fingerprint(), alpha, nodes)`` in
the process. On
the built-in scenarios it is at or below every hand-built yardstick plan of
``docs/maps.md`` (``tests/policy_bench/test_yardstick.py``). Where the planner finds no
plan, ``c_ref`` is ``nan`` and the episode's SPC falls back to its arrival (the realised
cost as reference).

``python benchmarks/reference_costs.py`` prints ``c_ref`` of every fixed-map built-in id at
the benchmark's alphas (the table of ``docs/benchmark.md``).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from pathlib import Path
from typing import Any

from ri_gym.baselines.expert import expert_nodes
from ri_gym.evaluation.metrics import spc

__all__ = ["REFERENCE_ALPHAS", "REFERENCE_NODES", "TABLE_FILE", "episode_spc",
           "reference_cost", "reference_nodes"]

#: RI-RRT* vertices of ``c_ref`` on the built-in ids with one fixed map (2x the expert's).
REFERENCE_NODES: dict[str, int] = {
    "ri_gym/Corridor1D-v0": 2 * expert_nodes("ri_gym/Corridor1D-v0"),
    "ri_gym/DiagonalWall-v0": 2 * expert_nodes("ri_gym/DiagonalWall-v0"),
    "ri_gym/MultiObstacle-v0": 2 * expert_nodes("ri_gym/MultiObstacle-v0"),
}

#: Alphas the fixed maps' reference plans are also made at (the benchmark's trade-off sweep).
REFERENCE_ALPHAS: tuple[float, ...] = (0.0, 0.1, 0.3, 1.0)

_CACHE: dict[tuple[str, float, int], tuple[float, float] | None] = {}

#: ``c_ref`` of the fixed built-in maps at :data:`REFERENCE_ALPHAS`, planned once and
#: stored (``python benchmarks/reference_costs.py --write``; a slow test re-plans it):
#: ``{map fingerprint: {"name": ..., "c_ref": {alpha: cost}}}``.
TABLE_FILE = Path(__file__).with_name("reference_costs.json")


@functools.cache
def _table() -> dict[str, dict[str, Any]]:
    if not TABLE_FILE.is_file():
        return {}
    return dict(json.loads(TABLE_FILE.read_text(encoding="utf-8")))


def reference_nodes(env_id: str) -> int:
    """The planner budget of ``c_ref`` on ``env_id``'s maps."""
    return REFERENCE_NODES.get(env_id, expert_nodes(env_id))


def _plan_terms(map_: Any, alpha: float, nodes: int) -> tuple[float, float] | None:
    """``(distance, bits)`` of RI-RRT*'s plan on ``map_`` at ``alpha`` (``None``: no plan)."""
    from ri_gym.baselines.rrt import NoPlanFound, plan_path

    key = (map_.fingerprint(), float(alpha), int(nodes))
    if key not in _CACHE:
        try:
            plan = plan_path(map_, alpha=float(alpha), nodes=int(nodes), seed=0)
            _CACHE[key] = (float(plan.distance), float(plan.bits))
        except NoPlanFound:
            _CACHE[key] = None
    return _CACHE[key]


def reference_cost(map_: Any, alpha: float, env_id: str, *, stored: bool = True) -> float:
    """``c_ref`` of ``map_`` at ``alpha``: the cheapest reference plan (``nan`` if none).

    The plans are made for the paper's goal, whatever ``goal_confidence`` the episode ran
    with: ``c_ref`` is a cost of the map and alpha, the same yardstick for every goal. A
    fixed built-in map at a stored alpha reads :data:`TABLE_FILE` (``stored=False`` plans).
    """
    if map_.goal.confidence is not None:
        map_ = dataclasses.replace(map_, goal=map_.goal.with_confidence(None))
    if stored and env_id in REFERENCE_NODES:
        entry = _table().get(map_.fingerprint(), {}).get("c_ref", {})
        if f"{float(alpha):g}" in entry:
            return float(entry[f"{float(alpha):g}"])
    alphas = [float(alpha)]
    budgets = [expert_nodes(env_id)]
    if env_id in REFERENCE_NODES:
        alphas += [a for a in REFERENCE_ALPHAS if a != float(alpha)]
        budgets.append(reference_nodes(env_id))
    terms = (_plan_terms(map_, a, n) for n in budgets for a in alphas)
    costs = [d + float(alpha) * b for d, b in (t for t in terms if t is not None)]
    return min(costs) if costs else math.nan


def episode_spc(record: dict[str, Any], c_ref: float) -> float:
    """SPC of one episode record (its ``arrival`` and ``cost``) against ``c_ref``."""
    if not math.isfinite(c_ref):
        return float(bool(record["arrival"]))
    return spc(record["arrival"], record["cost"], c_ref)
