"""Collision and success rates of the RI-RRT* expert and every heuristic, noise on.

Every policy runs ``--episodes`` seeded episodes (reset seeds ``0 .. N-1``) of each
built-in id with process, measurement and initial noise on, through
:func:`ri_gym.evaluation.rollout.evaluate`. The expert drives ``action_type="waypoint"`` (its
plan cached per map: RandomObstacles plans once per episode, so it gets
``--random-expert-episodes``); the heuristics drive the default discrete actions. A
planner failure counts as a failed episode ("no plan").

Usage::

    OMP_NUM_THREADS=1 python benchmarks/collision_rates.py --episodes 200 --out rates.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.baselines.expert import EXPERT_NODES, RIRRTExpert
from ri_gym.baselines.heuristics import heuristic_suite
from ri_gym.evaluation.rollout import evaluate


def _row(env_id: str, policy: str, summary: Any, seconds: float, failed: int = 0) -> dict:
    return {
        "id": env_id,
        "policy": policy,
        "episodes": summary.episodes + failed,
        "success_rate": (summary.success_rate * summary.episodes) / (summary.episodes + failed),
        "collision_rate": (summary.collision_rate * summary.episodes) / (summary.episodes + failed),
        "timeout_rate": summary.timeout_rate * summary.episodes / (summary.episodes + failed),
        "no_plan": failed,
        "true_in_goal_rate": summary.true_in_goal_rate,
        "mean_cost": summary.mean_cost,
        "mean_distance": summary.mean_distance,
        "mean_bits": summary.mean_bits,
        "seconds": round(seconds, 1),
    }


def _expert_rows(env_id: str, episodes: int) -> dict:
    import gymnasium as gym

    from ri_gym.baselines.rrt import NoPlanFound
    from ri_gym.evaluation.rollout import EvaluationSummary, rollout

    env = gym.make(env_id, action_type="waypoint")
    expert = RIRRTExpert(nodes=EXPERT_NODES[env_id])
    results, failed = [], 0
    start = time.perf_counter()
    for seed in range(episodes):
        try:
            results.append(rollout(env, expert, seed))
        except NoPlanFound:
            failed += 1
    summary = EvaluationSummary.from_results(results)
    return _row(env_id, "expert", summary, time.perf_counter() - start, failed)


def run(ids: list[str], episodes: int, random_expert_episodes: int) -> list[dict[str, Any]]:
    """One row per (id, policy)."""
    rows = []
    for env_id in ids:
        n_expert = random_expert_episodes if "Random" in env_id else episodes
        rows.append(_expert_rows(env_id, n_expert))
        for name, policy in heuristic_suite().items():
            start = time.perf_counter()
            summary = evaluate(env_id, policy, episodes, seed=0)
            rows.append(_row(env_id, name, summary, time.perf_counter() - start))
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| id | policy | episodes | success | collision | timeout | mean cost | mean bits |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['id'].split('/')[1]}` | {r['policy']} | {r['episodes']} "
            f"| {r['success_rate']:.1%} | {r['collision_rate']:.1%} | {r['timeout_rate']:.1%} "
            f"| {r['mean_cost']:.2f} | {r['mean_bits']:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--random-expert-episodes", type=int, default=50)
    parser.add_argument("--ids", nargs="*", default=list(EXPERT_NODES))
    parser.add_argument("--out", type=Path, default=None, help="write the rows as JSON here")
    args = parser.parse_args(argv)
    rows = run(args.ids, args.episodes, args.random_expert_episodes)
    print(markdown(rows))
    if args.out is not None:
        args.out.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
