"""CloneRegulariser: the actor is frozen in the critic warm-up; the KL keeps it near the clone."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

import ri_gym  # noqa: F401
from ri_gym.training.finetune import CloneRegulariser, kl_weight

ENV = "ri_gym/MultiObstacle-v0"


def _ppo(seed: int = 0, learning_rate: float = 3e-4) -> PPO:
    env = gym.make(ENV, n_headings=16)
    return PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=2, seed=seed,
               learning_rate=learning_rate, device="cpu")


def _actor(model: PPO) -> list[np.ndarray]:
    p = model.policy
    params = list(p.action_net.parameters()) + list(p.mlp_extractor.policy_net.parameters())
    return [t.detach().clone().numpy() for t in params]


def _critic(model: PPO) -> list[np.ndarray]:
    p = model.policy
    params = list(p.value_net.parameters()) + list(p.mlp_extractor.value_net.parameters())
    return [t.detach().clone().numpy() for t in params]


def _same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_the_warmup_trains_only_the_critic_then_releases_the_actor() -> None:
    model = _ppo()
    actor0, critic0 = _actor(model), _critic(model)
    cb = CloneRegulariser(critic_warmup=128, kl_coef=0.0)
    model.learn(64, callback=cb)  # one rollout, one update: inside the warm-up
    assert _same(_actor(model), actor0)
    assert not _same(_critic(model), critic0)
    assert all(p.requires_grad for p in model.policy.parameters())  # given back at the end
    model.learn(128, callback=CloneRegulariser(critic_warmup=128, kl_coef=0.0),
                reset_num_timesteps=False)
    assert not _same(_actor(model), actor0)


def _kl_to_start(coef: float) -> float:
    model = _ppo(seed=3, learning_rate=3e-3)
    start = _ppo(seed=3)
    start.policy.load_state_dict(model.policy.state_dict())
    cb = CloneRegulariser(critic_warmup=0, kl_coef=coef, kl_decay=10_000, kl_epochs=4)
    model.learn(512, callback=cb)
    obs = model.rollout_buffer.observations  # the states the last rollout visited
    o = th.as_tensor(obs.reshape((-1, *model.observation_space.shape)))
    with th.no_grad():
        p = start.policy.get_distribution(o).distribution
        q = model.policy.get_distribution(o).distribution
    return float(th.distributions.kl_divergence(p, q).mean())


@pytest.mark.slow
def test_the_kl_term_keeps_the_policy_nearer_the_one_it_started_from() -> None:
    free, pulled = _kl_to_start(0.0), _kl_to_start(20.0)
    assert free > 0.0
    assert pulled < 0.5 * free


def test_the_kl_weight_decays_linearly_after_the_warmup() -> None:
    assert kl_weight(0, 10, 2.0, 100) == 0.0
    assert kl_weight(10, 10, 2.0, 100) == 2.0
    assert kl_weight(60, 10, 2.0, 100) == pytest.approx(1.0)
    assert kl_weight(110, 10, 2.0, 100) == 0.0
    assert kl_weight(50, 10, 2.0, 0) == 0.0


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"critic_warmup": -1}, "critic_warmup must be an integer >= 0"),
    ({"kl_coef": float("nan")}, "kl_coef must be a finite number >= 0"),
    ({"batch_size": 0}, "batch_size must be > 0"),
])
def test_bad_arguments_are_one_line(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        CloneRegulariser(**kwargs)


def test_it_refuses_an_off_policy_model() -> None:
    from stable_baselines3 import DQN

    model = DQN("MlpPolicy", gym.make(ENV, n_headings=16), learning_starts=10, device="cpu")
    with pytest.raises(ValueError, match="needs an on-policy actor-critic"):
        model.learn(20, callback=CloneRegulariser())
