"""Speed of every ri_gym id next to Gymnasium's CartPole-v1, in one process, as ratios.

Three measurements, each against CartPole-v1 run the same way in the same process:

(a) **Env steps.** Each env takes uniformly random actions (pre-drawn from a seeded
    generator, so action sampling is not timed), resets when an episode ends (resets are
    timed: they are part of what a training loop pays), no rendering. Every id runs
    unwrapped and through ``gymnasium.make`` (TimeLimit, order enforcing and the passive
    checker). ``RandomObstacles-v0`` builds its pool of maps first (``RIEnv.build_pool``),
    as a run longer than this measurement has them built: the rate is the steady state,
    and what building the maps costs a reset is measured in (c).
(b) **PPO training.** Stable-Baselines3 PPO (``MlpPolicy``, 4 envs in a ``DummyVecEnv``
    built by ``make_vec_env``, ``n_steps=256``, CPU, ``torch.set_num_threads(1)``) learns
    on ``MultiObstacle-v0`` and on CartPole-v1, both models side by side, in alternating
    chunks of a few thousand timesteps: timesteps/s of the best chunk of each.
(c) **Resets.** ``RandomObstacles-v0`` (unwrapped) resets many times from one seed (a
    new map each time, drawn from its pool of seeded maps, whose cache is emptied
    first): milliseconds per reset amortised over all of them (building each map the
    first time it is drawn included), next to CartPole-v1's reset; also the mean of the
    resets that built their map and of those that found it built.

Times are CPU time of this process (``time.process_time``). Measurements are interleaved
(the step rates in chunks of 500 steps, each id with its own CartPole run, one id after the
other; ``--together`` interleaves all ids at once) and the best of ``--repeats`` rounds is
kept for each, so that load from other processes hurts both sides alike. Absolute rates
are noisy on shared machines; the ratios are what to compare.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_env.py --steps 20000 --repeats 3 --out bench.json
    OMP_NUM_THREADS=1 python benchmarks/bench_env.py --quick   # well under a minute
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
#: The id whose PPO training speed is compared with CartPole's.
PPO_ID = "ri_gym/MultiObstacle-v0"
#: The id whose reset time is measured.
RESET_ID = "ri_gym/RandomObstacles-v0"
#: Steps each env takes in turn (the step measurements are interleaved in such chunks).
CHUNK = 500
#: The clock: CPU time of this process, so that other jobs on a shared machine (which
#: take the CPU away from us, not add work to ours) distort the ratios less.
CLOCK = time.process_time


@dataclass
class Rate:
    """One measurement: steps per second and episodes completed."""

    steps_per_s: float
    episodes: int


def _kwargs(env_id: str) -> dict[str, Any]:
    kwargs: dict[str, Any] = {}
    if env_id == "ri_gym/Map-v0":
        from ri_gym.maps import random_obstacles

        kwargs["map"] = random_obstacles(MAP_V0_SEED).to_dict()
    return kwargs


def _make(env_id: str, wrapped: bool) -> gym.Env:
    env = gym.make(env_id, **_kwargs(env_id))
    return env if wrapped else env.unwrapped


class Stepper:
    """One env taking pre-drawn random actions, a chunk at a time (resets included)."""

    def __init__(self, env_id: str, steps: int, wrapped: bool, seed: int = 0) -> None:
        self.env = _make(env_id, wrapped)
        rng = np.random.default_rng(seed)
        n = int(self.env.action_space.n)  # type: ignore[attr-defined]
        self.actions = rng.integers(0, n, size=steps).tolist()
        self.limit = gym.spec(env_id).max_episode_steps or 500
        self.wrapped = wrapped
        build_pool = getattr(self.env.unwrapped, "build_pool", None)
        if build_pool is not None:  # RandomObstacles: its maps built, as a long run has them
            build_pool(progress=True)  # (once per process; building is timed in (c))
        self.env.reset(seed=seed)
        self.done = self.episodes = self.elapsed = 0
        self.seconds = 0.0

    def run(self, n: int) -> None:
        """Take the next ``n`` actions, adding their CPU time to :attr:`seconds`."""
        env, wrapped, limit, elapsed = self.env, self.wrapped, self.limit, self.elapsed
        actions = self.actions[self.done : self.done + n]
        start = CLOCK()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            elapsed += 1
            if terminated or truncated or (not wrapped and elapsed >= limit):
                env.reset()
                self.episodes += 1
                elapsed = 0
        self.seconds += CLOCK() - start
        self.done += len(actions)
        self.elapsed = elapsed


def measure(env_id: str, steps: int, wrapped: bool, seed: int = 0) -> Rate:
    """Random-action steps per second of one env (resets included)."""
    stepper = Stepper(env_id, steps, wrapped, seed)
    stepper.run(steps)
    stepper.env.close()
    return Rate(steps / stepper.seconds, stepper.episodes)


class PPORun:
    """An SB3 PPO model learning on one id, timed a chunk at a time."""

    def __init__(self, env_id: str, seed: int = 0) -> None:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env

        torch.set_num_threads(1)
        self.venv = make_vec_env(env_id, n_envs=4, seed=seed, env_kwargs=_kwargs(env_id))
        self.model = PPO("MlpPolicy", self.venv, n_steps=256, seed=seed, device="cpu", verbose=0)
        self.started = False

    def learn(self, timesteps: int) -> float:
        """Learn ``timesteps`` more; return the timesteps/s of this chunk (CPU time)."""
        before = self.model.num_timesteps
        start = CLOCK()
        self.model.learn(total_timesteps=timesteps, reset_num_timesteps=not self.started)
        seconds = CLOCK() - start
        self.started = True
        return (self.model.num_timesteps - before) / seconds


def measure_resets(env_id: str, resets: int, seed: int = 0) -> dict[str, float]:
    """Reset times of one unwrapped env [s]: amortised, and split by map-pool misses.

    The pool's cache (see :class:`ri_gym.maps.generator.MapPool`) is emptied first, so the
    amortised time includes building every map the resets draw; a reset that grew the
    cache built its map (``first``), the others found it built (``cached``).
    """
    try:
        from ri_gym.maps.generator import MapPool
    except ImportError:  # ri_gym before the map pool (to measure older code the same way)
        MapPool = None
    pooled = MapPool is not None and env_id == RESET_ID
    if pooled:
        MapPool.clear_cache()
    env = gym.make(env_id, **_kwargs(env_id)).unwrapped
    env.reset(seed=seed)
    first: list[float] = []
    cached: list[float] = []
    clock = CLOCK
    start = clock()
    for _ in range(resets):
        size = MapPool.cache_size() if pooled else -1
        t = clock()
        env.reset()
        built = MapPool.cache_size() > size if pooled else env_id == RESET_ID
        (first if built else cached).append(clock() - t)
    seconds = clock() - start
    env.close()
    return {
        "amortised": seconds / resets,
        "first": float(np.mean(first)) if first else float("nan"),
        "cached": float(np.mean(cached)) if cached else float("nan"),
        "maps_built": len(first),
    }


def run(
    steps: int, repeats: int, ids: list[str], *, together: bool = False
) -> list[dict[str, Any]]:
    """Best-of-``repeats`` step rates of each id and of CartPole-v1, both ways.

    Each id is measured against its own CartPole run, the two interleaved in chunks (so
    that load changes hit both alike), one id after the other. ``together=True``
    interleaves every id and CartPole in one set instead (the ids then also share the
    CPU caches with each other, which no training run does; reported for comparison).
    """
    groups = [ids] if together else [[env_id] for env_id in ids]
    rows = []
    for group in groups:
        best: dict[tuple[str, bool], Rate] = {}
        for _ in range(repeats):
            steppers = {
                (env_id, wrapped): Stepper(env_id, steps, wrapped, seed=int(wrapped))
                for env_id in ["CartPole-v1", *group]
                for wrapped in (False, True)
            }
            for _ in range(0, steps, CHUNK):  # interleaved: slow load changes hit all alike
                for stepper in steppers.values():
                    stepper.run(CHUNK)
            for key, stepper in steppers.items():
                rate = Rate(steps / stepper.seconds, stepper.episodes)
                stepper.env.close()
                if key not in best or rate.steps_per_s > best[key].steps_per_s:
                    best[key] = rate
        for env_id in group:
            row: dict[str, Any] = {"id": env_id}
            for wrapped, tag in ((False, "unwrapped"), (True, "make")):
                ours, cart = best[(env_id, wrapped)], best[("CartPole-v1", wrapped)]
                row[f"{tag}_steps_per_s"] = round(ours.steps_per_s)
                row[f"{tag}_vs_cartpole"] = round(ours.steps_per_s / cart.steps_per_s, 3)
                row[f"cartpole_{tag}_steps_per_s"] = round(cart.steps_per_s)
            row["episodes"] = best[(env_id, True)].episodes
            rows.append(row)
    return rows


def run_ppo(timesteps: int, repeats: int, env_id: str = PPO_ID) -> dict[str, Any]:
    """Best-of-chunks PPO timesteps/s of ``env_id`` and of CartPole-v1, interleaved.

    Both models are built first and learn one untimed rollout (``4 x 256`` timesteps);
    then ``2 * repeats`` chunks of ``timesteps / (2 * repeats)`` each (at least one
    rollout), alternating between the two, so that load changes hit both alike.
    """
    runs = {"CartPole-v1": PPORun("CartPole-v1"), env_id: PPORun(env_id)}
    for run in runs.values():
        run.learn(1024)  # warm-up: first rollout, torch's first calls
    chunk = max(1024, timesteps // (2 * repeats))
    best = dict.fromkeys(runs, 0.0)
    for _ in range(2 * repeats):
        for name, run in runs.items():
            best[name] = max(best[name], run.learn(chunk))
    for run in runs.values():
        run.venv.close()
    return {
        "id": env_id,
        "timesteps": chunk * 2 * repeats,
        "timesteps_per_s": round(best[env_id]),
        "cartpole_timesteps_per_s": round(best["CartPole-v1"]),
        "vs_cartpole": round(best[env_id] / best["CartPole-v1"], 3),
    }


def run_resets(resets: int, repeats: int, env_id: str = RESET_ID) -> dict[str, Any]:
    """Best-of-``repeats`` reset times of ``env_id`` (from an empty pool) and of CartPole-v1."""
    ours: dict[str, float] | None = None
    cart = float("inf")
    for _ in range(repeats):
        cart = min(cart, measure_resets("CartPole-v1", 20 * resets)["amortised"])
        rate = measure_resets(env_id, resets)
        if ours is None or rate["amortised"] < ours["amortised"]:
            ours = rate
    assert ours is not None
    return {
        "id": env_id,
        "resets": resets,
        "maps_built": ours["maps_built"],
        "ms_per_reset": round(1e3 * ours["amortised"], 3),
        "ms_first_draw": round(1e3 * ours["first"], 3),
        "ms_cached": round(1e3 * ours["cached"], 3),
        "cartpole_ms_per_reset": round(1e3 * cart, 5),
        "vs_cartpole": round(ours["amortised"] / cart, 1),
    }


def markdown(rows: list[dict[str, Any]]) -> str:
    """The step-rate rows as a Markdown table (each with the CartPole run it was timed with)."""
    lines = [
        "| id | unwrapped steps/s | CartPole | x CartPole | gymnasium.make steps/s | CartPole "
        "| x CartPole |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['id']}` | {r['unwrapped_steps_per_s']:,} "
            f"| {r['cartpole_unwrapped_steps_per_s']:,} | {r['unwrapped_vs_cartpole']:.3f} "
            f"| {r['make_steps_per_s']:,} | {r['cartpole_make_steps_per_s']:,} "
            f"| {r['make_vs_cartpole']:.3f} |"
        )
    return "\n".join(lines)


def markdown_ppo(row: dict[str, Any]) -> str:
    """The PPO row as a Markdown table."""
    return "\n".join(
        [
            "| PPO (MlpPolicy, 4 DummyVecEnv, n_steps 256) | timesteps/s | x CartPole |",
            "|---|---:|---:|",
            f"| `{row['id']}` | {row['timesteps_per_s']:,} | {row['vs_cartpole']:.2f} |",
            f"| `CartPole-v1` | {row['cartpole_timesteps_per_s']:,} | 1.00 |",
        ]
    )


def markdown_resets(row: dict[str, Any]) -> str:
    """The reset row as a Markdown table."""
    return "\n".join(
        [
            f"| reset, {row['resets']} from an empty map pool | ms per reset | x CartPole |",
            "|---|---:|---:|",
            f"| `{row['id']}` amortised | {row['ms_per_reset']:.3f} | {row['vs_cartpole']:,.0f} |",
            f"| ... the {row['maps_built']} resets that built their map | "
            f"{row['ms_first_draw']:.3f} | |",
            f"| ... the other resets (map already built) | {row['ms_cached']:.3f} | |",
            f"| `CartPole-v1` | {row['cartpole_ms_per_reset']:.4f} | 1 |",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="rounds (best one kept)")
    parser.add_argument("--ids", nargs="*", default=list(ENV_IDS), help="ids to measure")
    parser.add_argument("--ppo-timesteps", type=int, default=8192, help="PPO learn budget")
    parser.add_argument("--resets", type=int, default=5000, help="resets per reset measurement")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="small budgets (3000 steps, 1 round, 2048 PPO timesteps, 1000 resets)",
    )
    parser.add_argument("--no-ppo", action="store_true", help="skip the PPO measurement")
    parser.add_argument(
        "--together", action="store_true", help="interleave all ids at once (see run)"
    )
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON here")
    args = parser.parse_args(argv)
    if args.quick:
        args.steps, args.repeats, args.ppo_timesteps, args.resets = 3000, 1, 2048, 1000
    rows = run(args.steps, args.repeats, args.ids, together=args.together)
    print(markdown(rows))
    result: dict[str, Any] = {"steps": rows}
    if not args.no_ppo:
        result["ppo"] = run_ppo(args.ppo_timesteps, args.repeats)
        print()
        print(markdown_ppo(result["ppo"]))
    result["resets"] = run_resets(args.resets, args.repeats)
    print()
    print(markdown_resets(result["resets"]))
    if args.out is not None:
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
