"""rollout/evaluate: totals from info, seeding, summaries."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.baselines.heuristics import ClearanceTriggered
from ri_gym.evaluation.policy import AgentView, RandomPolicy
from ri_gym.evaluation.rollout import EpisodeResult, EvaluationSummary, evaluate, rollout


def test_rollout_totals_equal_a_hand_loop_over_the_same_episode() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    result = rollout(env, RandomPolicy(seed=4), seed=11)
    # oracle: replay the same episode by hand
    policy = RandomPolicy(seed=4)
    obs, info = env.reset(seed=11)
    policy.reset(AgentView(env))
    total, steps, done = 0.0, 0, False
    while not done:
        obs, r, term, trunc, info = env.step(policy(obs, info))
        total += r
        steps += 1
        done = term or trunc
    assert result.steps == steps and result.ret == pytest.approx(total)
    assert result.collision == info["collision"] and result.success == info["success"]
    assert result.ret == pytest.approx(-result.cost - result.penalty)


def test_evaluate_is_deterministic_and_summarises_its_episodes() -> None:
    a = evaluate("ri_gym/DiagonalWall-v0", RandomPolicy(seed=0), episodes=6, seed=3)
    b = evaluate(gym.make("ri_gym/DiagonalWall-v0"), RandomPolicy(seed=0), episodes=6, seed=3)
    assert a.results == b.results
    assert [r.seed for r in a.results] == [3, 4, 5, 6, 7, 8]
    assert a.collision_rate == sum(r.collision for r in a.results) / 6
    assert a.mean_return == pytest.approx(np.mean([r.ret for r in a.results]))
    assert a.success_rate + a.collision_rate + a.timeout_rate == pytest.approx(1.0)
    d = a.to_dict()
    assert "results" not in d and d["episodes"] == 6
    assert len(a.to_dict(with_episodes=True)["results"]) == 6


def test_timeouts_are_counted_as_truncated() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", max_episode_steps=3, horizon=3)
    result = rollout(env, ClearanceTriggered(), seed=0)
    assert result.truncated and not result.success and result.steps == 3
    assert result.penalty == env.unwrapped.timeout_penalty
    short = gym.make("ri_gym/DiagonalWall-v0", max_episode_steps=2)
    capped = rollout(short, ClearanceTriggered(), 0)
    assert capped.truncated and capped.steps == 2
    assert capped.penalty == short.unwrapped.timeout_penalty > 0


def test_success_means_are_nan_without_successes() -> None:
    r = EpisodeResult(0, 1, -1.0, 1.0, 0.0, 1.0, 0.0, 0, False, True, False, False, False)
    s = EvaluationSummary.from_results([r])
    assert s.collision_rate == 1.0 and math.isnan(s.success_cost)
    with pytest.raises(ValueError, match="no episodes"):
        EvaluationSummary.from_results([])


def test_evaluate_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError, match="episodes"):
        evaluate("ri_gym/DiagonalWall-v0", RandomPolicy(), episodes=0)
    with pytest.raises(ValueError, match="env_kwargs"):
        evaluate(gym.make("ri_gym/DiagonalWall-v0"), RandomPolicy(), 1, env_kwargs={"a": 1})
