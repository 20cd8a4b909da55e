"""A deployed policy's decision next to SB3's ``predict``, in one process, as ratios.

The zoo's generalist (``training/zoo/RandomTasks/ppo.zip``, or ``--model``) runs its own
tasks the way its card deploys it: the mode over the action masks, behind the chi^2
shield. At every state of ``--episodes`` such episodes (reset seeds from ``--seed``),
each of these is timed on that state, interleaved, best of ``--repeats`` calls:

* **anchor**: ``model.predict(obs, deterministic=True)``, Stable-Baselines3's inference;
* ``mode``: :class:`ri_gym.evaluation.SB3Policy` over the masks (the masks included);
* ``mode, modules``: the same action as ``predict`` computes it: the policy's torch
  modules, the masked softmax, its argmax (the path any other architecture takes);
* ``deployed``: :class:`ri_gym.evaluation.shield.ChiSquareShield` around ``mode``: the
  decision an episode's compute counts;
* ``one-move check``: the shield's sweep check of the policy's move,
  :meth:`ri_gym.geometry.CollisionChecker.edge_safe`, next to the same edge through the
  batched :meth:`~ri_gym.geometry.CollisionChecker.edges_safe`.

Times are CPU time of this process (``time.process_time_ns``) per call; the figures are
means over the states, in microseconds, and ratios against ``predict``. Both edge checks
and both actor paths must agree on every state (checked; a mismatch is an error).

Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_policy.py --episodes 50 --out bench_policy.json
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.evaluation.policy import AgentView, SB3Policy, agent_info
from ri_gym.evaluation.shield import ChiSquareShield
from ri_gym.fileio import atomic_write_text

#: The model measured by default: the zoo's generalist.
MODEL = Path(__file__).resolve().parents[1] / "training" / "zoo" / "RandomTasks" / "ppo.zip"
CLOCK = time.process_time_ns


def _best(repeats: int, fn: Callable[..., Any], *args: Any) -> tuple[float, Any]:
    """The fastest of ``repeats`` calls ``fn(*args)`` [us], and the call's result."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t = CLOCK()
        out = fn(*args)
        best = min(best, (CLOCK() - t) / 1e3)
    return best, out


def run(model_path: Path, episodes: int, seed: int, repeats: int) -> dict[str, Any]:
    """Per-state timings of each path over ``episodes`` deployed episodes."""
    import torch

    from ri_gym.policy_bench.specs import load_model, parse_spec

    torch.set_num_threads(1)
    spec = parse_spec(str(model_path))
    env = gym.make(spec.params["env_id"], **spec.env_kwargs)
    model, _ = load_model(model_path)
    mode = SB3Policy(model, masks=True)
    modules = SB3Policy(model, masks=True)
    actor = modules._probs
    if actor is None:
        raise ValueError(f"{model_path} has no categorical actor (PPO, A2C, MaskablePPO)")
    actor._layers = None  # the torch modules' path

    def normalised(obs: Any, view: AgentView) -> int:
        return int(np.argmax(actor.probabilities(obs, view.action_masks())))
    deployed = ChiSquareShield(SB3Policy(model, masks=True))
    times: dict[str, list[float]] = {k: [] for k in
                                     ("predict", "mode", "mode, modules", "deployed",
                                      "edge_safe", "edges_safe")}
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        for p in (mode, deployed):
            p.reset(AgentView(env, seed=seed + k))
        view = AgentView(env, seed=seed + k)
        checker, W = view.map.checker, view.W
        moves = np.asarray(view.moves(), dtype=np.float64)
        lengths = np.linalg.norm(moves, axis=-1)
        while True:
            ai = agent_info(info)
            t, _ = _best(repeats, model.predict, obs, True)
            times["predict"].append(t)
            t, a = _best(repeats, mode, obs, ai)
            times["mode"].append(t)
            t, b = _best(repeats, normalised, obs, view)
            times["mode, modules"].append(t)
            if a != b:
                raise RuntimeError(f"the actor's paths disagree on seed {seed + k}: {a} != {b}")
            t, action = _best(repeats, deployed, obs, ai)
            times["deployed"].append(t)
            heading = deployed._decode[a][0]
            if heading >= 0 and lengths[heading] > 0:
                m = np.asarray(ai["belief_mean"], dtype=np.float64)
                P = np.asarray(ai["belief_cov"], dtype=np.float64)
                end, grown = m + moves[heading], P + lengths[heading] * W
                t, one = _best(repeats, checker.edge_safe, m, P, end, grown, W)
                times["edge_safe"].append(t)
                t, many = _best(repeats, checker.edges_safe, m, P, end[None], grown[None], W)
                times["edges_safe"].append(t)
                if bool(many[0]) != one:
                    raise RuntimeError(f"the edge checks disagree on seed {seed + k}")
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
    env.close()
    us = {k: float(np.mean(v)) for k, v in times.items()}
    return {"model": str(model_path), "episodes": episodes, "seed": seed, "repeats": repeats,
            "states": len(times["predict"]), "checked_moves": len(times["edge_safe"]),
            "us": us}


def markdown(result: dict[str, Any]) -> str:
    """The result as a Markdown table."""
    us = result["us"]
    rows = [
        ("SB3 `model.predict(obs, deterministic=True)` (anchor)", us["predict"], us["predict"]),
        ("`SB3Policy` mode over the masks", us["mode"], us["predict"]),
        ("the same through the torch modules and the softmax", us["mode, modules"],
         us["predict"]),
        ("deployed: `ChiSquareShield` around it", us["deployed"], us["predict"]),
        ("one-move check `edge_safe`", us["edge_safe"], us["edges_safe"]),
        ("the same edge through `edges_safe` (anchor of the row above)", us["edges_safe"],
         us["edges_safe"]),
    ]
    lines = [f"{result['states']} states of {result['episodes']} episodes "
             f"({result['checked_moves']} moves checked)", "",
             "| path | us a call | ratio to its anchor |", "|---|---:|---:|"]
    lines += [f"| {name} | {t:.1f} | {t / ref:.2f}x |" for name, t, ref in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=MODEL, help="a model zip with its card")
    parser.add_argument("--episodes", type=int, default=50, help="deployed episodes")
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    parser.add_argument("--repeats", type=int, default=3, help="calls per state (best kept)")
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON here")
    args = parser.parse_args(argv)
    result = run(args.model, args.episodes, args.seed, args.repeats)
    print(markdown(result))
    if args.out is not None:
        atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
