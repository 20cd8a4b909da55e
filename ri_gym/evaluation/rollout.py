"""The one episode loop that every policy goes through, and its summary statistics.

:func:`rollout` hands a policy only what an agent may know (an
:class:`~ri_gym.evaluation.policy.AgentView` at reset, the observation and
:func:`~ri_gym.evaluation.policy.agent_info` at every step); it sums the env's full
``info`` (truth included) into the :class:`EpisodeResult` for analysis.

>>> from ri_gym.evaluation.policy import RandomPolicy
>>> summary = evaluate("ri_gym/Corridor1D-v0", RandomPolicy(seed=0), episodes=3, seed=0)
>>> summary.episodes, 0.0 <= summary.success_rate <= 1.0
(3, True)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym

from ri_gym.evaluation.metrics import arrival
from ri_gym.evaluation.policy import AgentView, Policy, agent_info

__all__ = ["EpisodeResult", "EvaluationSummary", "evaluate", "rollout"]


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode did, summed from the env's ``info``.

    Attributes:
        seed: The ``reset`` seed.
        steps: Steps taken.
        ret: Sum of rewards.
        distance: Sum of ``info["distance"]`` [m].
        bits: Sum of ``info["bits"]``.
        cost: Sum of ``info["cost"]`` (``distance + alpha * bits``).
        penalty: Sum of ``info["penalty"]``.
        senses: Number of steps that sensed.
        success: The belief reached the goal region.
        collision: The true robot touched an obstacle.
        truncated: The time limit ended the episode.
        true_in_goal: The true position was in the goal box at the end.
        arrival: The robot got there: ``true_in_goal`` and no collision
            (:func:`ri_gym.evaluation.metrics.arrival`).
        policy_seconds: Wall time spent inside the policy (its ``reset``, e.g. planning,
            and every action, e.g. inference) [s]; the only timing-dependent field.
    """

    seed: int
    steps: int
    ret: float
    distance: float
    bits: float
    cost: float
    penalty: float
    senses: int
    success: bool
    collision: bool
    truncated: bool
    true_in_goal: bool
    arrival: bool
    policy_seconds: float = field(default=0.0, compare=False)


def rollout(env: gym.Env, policy: Policy, seed: int) -> EpisodeResult:
    """Run one episode of ``policy`` in ``env``.

    Args:
        env: An ri_gym env (usually from ``gymnasium.make``, with its ``TimeLimit``).
        policy: Any :class:`~ri_gym.evaluation.policy.Policy`.
        seed: Seed of ``env.reset``.

    The episode ends when the env terminates or its time limit truncates it (set the
    limit with ``gymnasium.make(..., max_episode_steps=N)``: the env then charges its
    timeout penalty on that step).

    Returns:
        The episode's totals.
    """
    obs, info = env.reset(seed=seed)
    clock = time.perf_counter()
    policy.reset(AgentView(env, seed=seed))
    policy_seconds = time.perf_counter() - clock
    steps = senses = 0
    ret = distance = bits = cost = penalty = 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        clock = time.perf_counter()
        action = policy(obs, agent_info(info))
        policy_seconds += time.perf_counter() - clock
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        ret += float(reward)
        distance += float(info["distance"])
        bits += float(info["bits"])
        cost += float(info["cost"])
        penalty += float(info["penalty"])
        senses += int(bool(info["sensed"]))
    return EpisodeResult(
        seed=seed,
        steps=steps,
        ret=ret,
        distance=distance,
        bits=bits,
        cost=cost,
        penalty=penalty,
        senses=senses,
        success=bool(info["success"]),
        collision=bool(info["collision"]),
        truncated=bool(truncated and not terminated),
        true_in_goal=bool(info["true_in_goal"]),
        arrival=arrival(info["true_in_goal"], info["collision"]),
        policy_seconds=policy_seconds,
    )


def _mean(values: list[float]) -> float:
    return math.fsum(values) / len(values) if values else float("nan")


@dataclass(frozen=True)
class EvaluationSummary:
    """Rates and means over the episodes of :func:`evaluate`.

    ``mean_*`` average over all episodes; ``success_*`` only over successful ones
    (``nan`` if none succeeded).
    """

    episodes: int
    success_rate: float
    collision_rate: float
    timeout_rate: float
    true_in_goal_rate: float
    arrival_rate: float
    mean_return: float
    mean_distance: float
    mean_bits: float
    mean_cost: float
    mean_steps: float
    mean_senses: float
    success_cost: float
    success_bits: float
    results: tuple[EpisodeResult, ...] = field(repr=False)

    @classmethod
    def from_results(cls, results: list[EpisodeResult]) -> EvaluationSummary:
        """Summarise a list of episode results."""
        n = len(results)
        if n == 0:
            raise ValueError("no episodes to summarise")
        won = [r for r in results if r.success]
        return cls(
            episodes=n,
            success_rate=len(won) / n,
            collision_rate=sum(r.collision for r in results) / n,
            timeout_rate=sum(r.truncated for r in results) / n,
            true_in_goal_rate=sum(r.true_in_goal for r in results) / n,
            arrival_rate=sum(r.arrival for r in results) / n,
            mean_return=_mean([r.ret for r in results]),
            mean_distance=_mean([r.distance for r in results]),
            mean_bits=_mean([r.bits for r in results]),
            mean_cost=_mean([r.cost for r in results]),
            mean_steps=_mean([float(r.steps) for r in results]),
            mean_senses=_mean([float(r.senses) for r in results]),
            success_cost=_mean([r.cost for r in won]),
            success_bits=_mean([r.bits for r in won]),
            results=tuple(results),
        )

    def to_dict(self, with_episodes: bool = False) -> dict[str, Any]:
        """A JSON-ready dictionary (episodes included on request)."""
        d = asdict(self)
        if not with_episodes:
            d.pop("results")
        return d


def evaluate(
    env_id_or_env: str | gym.Env,
    policy: Policy,
    episodes: int,
    seed: int = 0,
    *,
    env_kwargs: Mapping[str, Any] | None = None,
    callback: Callable[[int, EpisodeResult], None] | None = None,
) -> EvaluationSummary:
    """Run ``episodes`` episodes (reset seeds ``seed, seed + 1, ...``) and summarise them.

    Args:
        env_id_or_env: A registered id (made with ``env_kwargs``) or an env.
        policy: Any :class:`~ri_gym.evaluation.policy.Policy` (wrap SB3 models in
            :class:`~ri_gym.evaluation.policy.SB3Policy`).
        episodes: Number of episodes, ``>= 1``.
        seed: Seed of the first episode.
        env_kwargs: Keyword arguments of ``gymnasium.make`` (only with an id).
        callback: Called after each episode with its index and result (progress bars).

    Returns:
        The summary, with every episode's result.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes!r}")
    if isinstance(env_id_or_env, str):
        env = gym.make(env_id_or_env, **dict(env_kwargs or {}))
        owned = True
    else:
        if env_kwargs:
            raise ValueError("env_kwargs apply only when an env id is given")
        env, owned = env_id_or_env, False
    try:
        results = []
        for k in range(episodes):
            result = rollout(env, policy, seed + k)
            results.append(result)
            if callback is not None:
                callback(k, result)
    finally:
        if owned:
            env.close()
    return EvaluationSummary.from_results(results)
