"""Steps per second of every ri_gym id next to Gymnasium's CartPole-v1, in one process.

Each env takes uniformly random actions (pre-drawn from a seeded generator, so action
sampling is not timed), resets when an episode ends (resets are timed: they are part of
what a training loop pays), no rendering. Every id runs unwrapped and through
``gymnasium.make`` (TimeLimit, order enforcing and the passive checker); CartPole-v1 is
measured the same way in the same run, interleaved, and the best of ``--repeats``
rounds is kept for each so that load from other processes hurts everyone alike.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_env.py --steps 20000 --repeats 3 --out bench.json
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.envs import ENV_IDS

#: The map Map-v0 runs in the benchmark (a seeded random map, as a dict).
MAP_V0_SEED = 11


@dataclass
class Rate:
    """One measurement: steps per second and episodes completed."""

    steps_per_s: float
    episodes: int


def _make(env_id: str, wrapped: bool) -> gym.Env:
    kwargs: dict[str, Any] = {}
    if env_id == "ri_gym/Map-v0":
        from ri_gym.maps import random_obstacles

        kwargs["map"] = random_obstacles(MAP_V0_SEED).to_dict()
    env = gym.make(env_id, **kwargs)
    return env if wrapped else env.unwrapped


def measure(env_id: str, steps: int, wrapped: bool, seed: int = 0) -> Rate:
    """Random-action steps per second of one env (resets included)."""
    env = _make(env_id, wrapped)
    rng = np.random.default_rng(seed)
    n = int(env.action_space.n)  # type: ignore[attr-defined]
    actions = rng.integers(0, n, size=steps).tolist()
    limit = gym.spec(env_id).max_episode_steps or 500
    env.reset(seed=seed)
    episodes = elapsed = 0
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        elapsed += 1
        if terminated or truncated or (not wrapped and elapsed >= limit):
            env.reset()
            episodes += 1
            elapsed = 0
    seconds = time.perf_counter() - start
    env.close()
    return Rate(steps / seconds, episodes)


def run(steps: int, repeats: int, ids: list[str]) -> list[dict[str, Any]]:
    """Best-of-``repeats`` rates of CartPole-v1 and each id, both ways."""
    best: dict[tuple[str, bool], Rate] = {}
    for _ in range(repeats):
        for env_id in ["CartPole-v1", *ids]:
            for wrapped in (False, True):
                rate = measure(env_id, steps, wrapped)
                key = (env_id, wrapped)
                if key not in best or rate.steps_per_s > best[key].steps_per_s:
                    best[key] = rate
    rows = []
    for env_id in ids:
        row: dict[str, Any] = {"id": env_id}
        for wrapped, tag in ((False, "unwrapped"), (True, "make")):
            ours, cart = best[(env_id, wrapped)], best[("CartPole-v1", wrapped)]
            row[f"{tag}_steps_per_s"] = round(ours.steps_per_s)
            row[f"{tag}_vs_cartpole"] = round(ours.steps_per_s / cart.steps_per_s, 3)
            row[f"cartpole_{tag}_steps_per_s"] = round(cart.steps_per_s)
        row["episodes"] = best[(env_id, True)].episodes
        rows.append(row)
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| id | unwrapped steps/s | x CartPole | gymnasium.make steps/s | x CartPole |",
        "|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['id']}` | {r['unwrapped_steps_per_s']:,} | {r['unwrapped_vs_cartpole']:.2f} "
            f"| {r['make_steps_per_s']:,} | {r['make_vs_cartpole']:.2f} |"
        )
    r0 = rows[0]
    lines.append(
        f"| `CartPole-v1` | {r0['cartpole_unwrapped_steps_per_s']:,} | 1.00 "
        f"| {r0['cartpole_make_steps_per_s']:,} | 1.00 |"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="rounds (best one kept)")
    parser.add_argument("--ids", nargs="*", default=list(ENV_IDS), help="ids to measure")
    parser.add_argument("--out", type=Path, default=None, help="write the rows as JSON here")
    args = parser.parse_args(argv)
    rows = run(args.steps, args.repeats, args.ids)
    print(markdown(rows))
    if args.out is not None:
        args.out.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
