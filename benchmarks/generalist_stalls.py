r"""How a learned policy ends its episodes, and where its timeouts stand still.

Runs each model (deterministic, in the env of its card, on the env's own tasks: a run's
training maps, ``random_map``, are left out) on reset seeds ``--seed`` .. ``--seed +
--episodes - 1`` and counts successes, crashes and timeouts, with the mean cost and bits
of the successes. ``--sample`` draws each action from the policy's probabilities instead,
as ``MODEL.zip@sample`` does in ``ri-gym evaluate`` (:class:`ri_gym.evaluation.SB3Policy`
with ``deterministic=False``: a NumPy generator seeded by each episode's reset seed, apart
from the env's ``np_random``). ``--mask`` takes the mode (or the draw) over the env's
action masks only (``SB3Policy(masks=True)``: no action that changes nothing), for a model
trained without them; a ``MaskablePPO`` model, or one whose card says ``masks``, always
gets them. A model whose card says ``shield`` (trained behind the chi^2 shield) runs
behind it, as everywhere. For every timeout it reports the action the policy repeats over
its last 50 steps (heading and sense level; "stay" is the last heading), its probability
under the policy, the probability of every "stay" action together, and the geodesic
cost-to-go of the belief's mean where it stopped (with continuous actions: the action it
repeats, rounded to 3 decimals, and whether it moves; no probabilities). A policy that
stands still near the goal (a small cost-to-go) is stuck on the goal's criterion; one that
stands far from it, with its mass spread over many actions, is undecided between routes.
No planner runs: this takes a minute or two per 200 episodes.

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
from ri_gym.evaluation.policy import AgentView, SB3Policy, agent_info
from ri_gym.evaluation.shield import ChiSquareShield
from ri_gym.fileio import atomic_write_text
from ri_gym.policy_bench.specs import load_model, parse_spec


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


def stalls(path: Path, episodes: int, seed: int, sample: bool = False,
           mask: bool = False) -> dict[str, Any]:
    """Outcomes of ``episodes`` episodes of the model at ``path``, and its timeouts."""
    import torch

    torch.set_num_threads(1)
    spec = parse_spec(str(path))  # the env kwargs `ri-gym evaluate` gives the model
    env = gym.make(spec.params["env_id"], **spec.env_kwargs)
    model, _ = load_model(path)
    u = env.unwrapped
    continuous = isinstance(env.action_space, gym.spaces.Box)
    pairs = [] if continuous else _actions(env)
    stay = u.n_headings - 1
    counts: Counter[str] = Counter()
    timeouts: list[dict[str, Any]] = []
    costs: list[float] = []
    bits: list[float] = []
    over_masks = mask or bool(spec.params.get("mask"))  # --mask, or the card's masks
    policy: Any = SB3Policy(model, deterministic=not sample, masks=True if over_masks else None)
    masked = policy.masked
    if spec.params.get("shield"):  # trained behind the chi^2 shield: its card runs it there
        policy = ChiSquareShield(policy)
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        policy.reset(AgentView(env, seed=seed + k))
        last: list[int] = []
        while True:
            action = policy(obs, agent_info(info))
            last = [*last[-49:], tuple(np.round(np.asarray(action, dtype=np.float64), 3).tolist())
                    if continuous else action]
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        kind = "success" if info["success"] else "collision" if info["collision"] else "timeout"
        counts[kind] += 1
        if kind == "success":
            costs.append(float(info["episode_cost"]))
            bits.append(float(info["episode_bits"]))
        if kind == "timeout" and continuous:
            repeated, times = Counter(last).most_common(1)[0]
            timeouts.append({
                "seed": seed + k, "alpha": float(u.alpha), "action": list(repeated),
                "stays": not float(np.linalg.norm(u.command(np.array(repeated))[0])) > 0,
                "share_of_last_50": times / len(last), "probability": None,
                "stay_probability": None,
                "cost_to_go": float(u.geodesic_field().value(info["belief_mean"])),
            })
        elif kind == "timeout":
            with torch.no_grad():
                dist = model.policy.get_distribution(torch.as_tensor(obs[None]))
                probs = dist.distribution.probs[0].numpy()
            repeated, times = Counter(last).most_common(1)[0]
            timeouts.append({
                "seed": seed + k,
                "alpha": float(u.alpha),
                "action": pairs[repeated],
                "stays": pairs[repeated][0] == stay,
                "share_of_last_50": times / len(last),
                "probability": float(probs[repeated]),
                "stay_probability": float(sum(p for p, (h, _) in zip(probs, pairs, strict=True)
                                              if h == stay)),
                "cost_to_go": float(u.geodesic_field().value(info["belief_mean"])),
            })
    return {"model": str(path), "episodes": episodes, "seed": seed, "sample": sample,
            "mask": masked, "shield": bool(spec.params.get("shield")),
            **{k: counts[k] / episodes for k in ("success", "collision", "timeout")},
            "success_cost": float(np.mean(costs)) if costs else None,
            "success_bits": float(np.mean(bits)) if bits else None,
            "timeouts": timeouts}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("models", nargs="+", type=Path)
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sample", action="store_true",
                   help="draw the actions from the policy (seeded per episode)")
    p.add_argument("--mask", action="store_true",
                   help="only the actions the env's action masks allow")
    p.add_argument("--out", type=Path)
    a = p.parse_args(argv)
    results = [stalls(m, a.episodes, a.seed, a.sample, a.mask) for m in a.models]
    print("| model | actions | success | collision | timeout | cost of successes | bits |"
          " timeouts within 1 m of the goal | timeouts repeating a stay |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        near = [t for t in r["timeouts"] if t["cost_to_go"] < 1.0]
        stay = [t for t in r["timeouts"] if t["stays"]]
        n = len(r["timeouts"])
        cost = "-" if r["success_cost"] is None else f"{r['success_cost']:.2f}"
        b = "-" if r["success_bits"] is None else f"{r['success_bits']:.1f}"
        actions = ("sampled" if r["sample"] else "deterministic") + (
            ", masked" if r["mask"] else "")
        print(f"| `{r['model']}` | {actions} | "
              f"{r['success']:.3f} | {r['collision']:.3f} | {r['timeout']:.3f} | {cost} | {b} | "
              f"{len(near)} of {n} | {len(stay)} of {n} |")
    if a.out:
        atomic_write_text(a.out, json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
