r"""The RI-RRT* plan in each action space: the waypoint expert and the plan follower.

The table "Expert costs in each action space" of docs/training.md: for each paper id, the
waypoint expert (``rrt``) and :class:`ri_gym.baselines.expert.RIRRTFollower` with 16 and 8
discrete headings (2 in 1-D) and with continuous actions, all following the same smoothed
RI-RRT* plan (planner vertices: the expert's per env), on reset seeds ``--seed`` ..
``--seed + --episodes - 1`` with noise on. Printed: success rate / mean cost of successful
episodes, and arrival rate, per cell; ``--goal-confidence 0.9`` runs them for the goal
that means arrival.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/follower_costs.py --episodes 200 --seed 1000
"""

from __future__ import annotations

import argparse
from typing import Any

from ri_gym.baselines.expert import RIRRTExpert, RIRRTFollower, expert_nodes
from ri_gym.evaluation import evaluate

ENVS = ("ri_gym/Corridor1D-v0", "ri_gym/DiagonalWall-v0", "ri_gym/MultiObstacle-v0")


def variants(env_id: str) -> list[tuple[str, Any, dict[str, Any]]]:
    """``(label, policy, env kwargs)`` of the four columns."""
    nodes = expert_nodes(env_id)
    cache: dict[Any, Any] = {}
    one_d = env_id.endswith("Corridor1D-v0")
    return [
        ("waypoint expert (`rrt`)", RIRRTExpert(nodes=nodes, cache=cache),
         {"action_type": "waypoint"}),
        ("discrete follower, 16 headings (2 in 1-D)", RIRRTFollower(nodes=nodes, cache=cache),
         {} if one_d else {"n_headings": 16}),
        ("discrete follower, 8 headings", RIRRTFollower(nodes=nodes, cache=cache), {}),
        ("continuous follower", RIRRTFollower(nodes=nodes, cache=cache),
         {"action_type": "continuous"}),
    ]


def main(argv: list[str] | None = None) -> int:
    """Evaluate every variant; print the Markdown table."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--goal-confidence", type=float, default=None)
    args = parser.parse_args(argv)
    extra = {} if args.goal_confidence is None else {"goal_confidence": args.goal_confidence}
    header = None
    rows = []
    for env_id in ENVS:
        cells, labels = [], []
        for label, policy, kwargs in variants(env_id):
            s = evaluate(env_id, policy, args.episodes, args.seed, env_kwargs={**kwargs, **extra})
            cells.append(f"{s.success_rate:.3f} / {s.success_cost:.2f} ({s.arrival_rate:.3f})")
            labels.append(label)
        header = header or labels
        rows.append(f"| `{env_id.split('/')[-1]}` | " + " | ".join(cells) + " |")
    assert header is not None
    print("| env | " + " | ".join(header) + " |")
    print("|---|" + "---:|" * len(header))
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
