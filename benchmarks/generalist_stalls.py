r"""How a learned discrete policy ends its episodes, and where its timeouts stand still.

Runs each model (deterministic, in the env of its card) on reset seeds ``--seed`` ..
``--seed + --episodes - 1`` and counts successes, crashes and timeouts. For every timeout
it reports the action the policy repeats over its last 50 steps (heading and sense level;
"stay" is the last heading), its probability under the policy, the probability of every
"stay" action together, and the geodesic cost-to-go of the belief's mean where it
stopped. A policy that stands still near the goal (a small cost-to-go) is stuck on the
goal's criterion; one that stands far from it, with its mass spread over many actions, is
undecided between routes. No planner runs: this takes a minute or two per 200 episodes.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/generalist_stalls.py \
        training/zoo/RandomTasks/ppo.zip runs/tasks/best_model.zip --episodes 200
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import ri_gym  # noqa: F401
from ri_gym.fileio import atomic_write_text
from ri_gym.policy_bench.specs import model_metadata


def _actions(env: gym.Env) -> list[tuple[int, int]]:
    """``(heading, level)`` of every discrete action index of ``env``."""
    u = env.unwrapped
    pairs = [(h, lvl) for h in range(u.n_headings) for lvl in range(u.n_levels)]
    out: dict[int, tuple[int, int]] = {}
    for h, lvl in pairs:
        try:
            out[u.discrete_action(h, lvl)] = (h, lvl)
        except ValueError:  # "stay" without a sense, under allow_noop=False
            continue
    return [out[k] for k in range(len(out))]


def stalls(path: Path, episodes: int, seed: int) -> dict[str, Any]:
    """Outcomes of ``episodes`` episodes of the model at ``path``, and its timeouts."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    meta = model_metadata(path)
    env = gym.make(str(meta["env_id"]), **dict(meta.get("env_kwargs") or {}))
    model = PPO.load(str(path), device="cpu")
    u = env.unwrapped
    pairs = _actions(env)
    stay = u.n_headings - 1
    counts: Counter[str] = Counter()
    timeouts: list[dict[str, Any]] = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        last: list[int] = []
        while True:
            action, _ = model.predict(obs, deterministic=True)
            last = [*last[-49:], int(action)]
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        kind = "success" if info["success"] else "collision" if info["collision"] else "timeout"
        counts[kind] += 1
        if kind == "timeout":
            with torch.no_grad():
                dist = model.policy.get_distribution(torch.as_tensor(obs[None]))
                probs = dist.distribution.probs[0].numpy()
            repeated, times = Counter(last).most_common(1)[0]
            field = u._setup.field
            timeouts.append({
                "seed": seed + k,
                "alpha": float(u.alpha),
                "action": pairs[repeated],
                "stays": pairs[repeated][0] == stay,
                "share_of_last_50": times / len(last),
                "probability": float(probs[repeated]),
                "stay_probability": float(sum(p for p, (h, _) in zip(probs, pairs, strict=True)
                                              if h == stay)),
                "cost_to_go": None if field is None else float(field.value(info["belief_mean"])),
            })
    return {"model": str(path), "episodes": episodes, "seed": seed,
            **{k: counts[k] / episodes for k in ("success", "collision", "timeout")},
            "timeouts": timeouts}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("models", nargs="+", type=Path)
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path)
    a = p.parse_args(argv)
    results = [stalls(m, a.episodes, a.seed) for m in a.models]
    print("| model | success | collision | timeout | timeouts within 1 m of the goal |"
          " timeouts repeating a stay |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in results:
        near = [t for t in r["timeouts"] if t["cost_to_go"] is not None and t["cost_to_go"] < 1]
        stay = [t for t in r["timeouts"] if t["stays"]]
        print(f"| `{r['model']}` | {r['success']:.3f} | {r['collision']:.3f} | "
              f"{r['timeout']:.3f} | {len(near)} of {len(r['timeouts'])} | "
              f"{len(stay)} of {len(r['timeouts'])} |")
    if a.out:
        atomic_write_text(a.out, json.dumps(results, indent=1))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
