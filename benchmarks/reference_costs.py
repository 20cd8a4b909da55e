"""``c_ref`` of the fixed-map built-in ids at the benchmark's alphas: the docs' table.

``c_ref`` is :func:`ri_gym.baselines.reference.reference_cost` (RI-RRT*'s planned cost at
:func:`~ri_gym.baselines.reference.reference_nodes`), the reference cost that SPC divides
by.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/reference_costs.py [--ids ri_gym/MultiObstacle-v0]
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.baselines.expert import expert_nodes
from ri_gym.baselines.reference import REFERENCE_NODES, reference_cost, reference_nodes
from ri_gym.policy_bench.benchmark import TRADEOFF_ALPHAS, registered_alpha


def table(alphas: dict[str, list[float]]) -> str:
    """The Markdown table of ``c_ref`` per id and alpha."""
    lines = ["| id | nodes (expert, 2x) | alpha | c_ref |", "|---|---:|---:|---:|"]
    for env_id, values in alphas.items():
        env = gym.make(env_id)
        env.reset(seed=0)
        map_ = env.unwrapped.map  # type: ignore[attr-defined]
        for a in values:
            nodes = f"{expert_nodes(env_id)}, {reference_nodes(env_id)}"
            lines.append(f"| `{env_id}` | {nodes} | {a:g} | "
                         f"{reference_cost(map_, a, env_id):.4f} |")
        env.close()
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print ``c_ref`` of the fixed-map built-in ids at the benchmark's alphas."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--ids", nargs="*", default=list(REFERENCE_NODES))
    args = parser.parse_args(argv)
    print(table({e: sorted({registered_alpha(e), *TRADEOFF_ALPHAS}) for e in args.ids}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
