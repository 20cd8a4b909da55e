"""``c_ref`` of the fixed-map built-in ids at the benchmark's alphas: the docs' table.

``c_ref`` is :func:`ri_gym.baselines.reference.reference_cost` (RI-RRT*'s planned cost at
:func:`~ri_gym.baselines.reference.reference_nodes`), the reference cost that SPC divides
by.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/reference_costs.py [--ids ri_gym/MultiObstacle-v0]
    OMP_NUM_THREADS=1 python benchmarks/reference_costs.py --write   # re-plan the stored table

``--write`` plans every fixed built-in map at every alpha of ``REFERENCE_ALPHAS`` (about a
minute on 2 cores) and writes ``baselines/reference_costs.json``, the table that
``reference_cost`` reads instead of planning.
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.baselines.expert import expert_nodes
from ri_gym.baselines.reference import (
    REFERENCE_ALPHAS,
    REFERENCE_NODES,
    TABLE_FILE,
    reference_cost,
    reference_nodes,
)
from ri_gym.fileio import atomic_write_text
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


def planned_table() -> dict[str, dict[str, object]]:
    """The stored table, planned afresh: ``{fingerprint: {"name", "c_ref": {alpha: cost}}}``."""
    out: dict[str, dict[str, object]] = {}
    for env_id in REFERENCE_NODES:
        env = gym.make(env_id)
        env.reset(seed=0)
        map_ = env.unwrapped.map  # type: ignore[attr-defined]
        env.close()
        out[map_.fingerprint()] = {"name": map_.name, "id": env_id, "c_ref": {
            f"{a:g}": reference_cost(map_, a, env_id, stored=False) for a in REFERENCE_ALPHAS}}
    return out


def main(argv: list[str] | None = None) -> int:
    """Print ``c_ref`` of the fixed-map built-in ids at the benchmark's alphas."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--ids", nargs="*", default=list(REFERENCE_NODES))
    parser.add_argument("--write", action="store_true",
                        help=f"re-plan the stored table into {TABLE_FILE.name}")
    args = parser.parse_args(argv)
    if args.write:
        import json

        atomic_write_text(TABLE_FILE, json.dumps(planned_table(), indent=1, sort_keys=True)
                          + "\n")
        print(f"wrote {TABLE_FILE}")
    print(table({e: sorted({registered_alpha(e), *TRADEOFF_ALPHAS}) for e in args.ids}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
