"""Rendering, vector envs (Gymnasium and SB3) and video recording of the ri_gym envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401


@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_rgb_array_frames_show_the_episode(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array", render_size=240)
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[1] == 240
    for _ in range(4):
        env.step(env.unwrapped.discrete_action(0, 2))  # move and sense
    later = env.render()
    assert later.shape == first.shape
    assert np.any(later != first)  # the robot, its ellipse and the trail moved
    env.close()


def test_human_mode_is_headless_safe() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", render_mode="human")
    env.reset(seed=0)
    env.step(0)
    assert env.render() is None
    env.close()


def test_render_collection_wrapper_collects_frames() -> None:
    env = gym.wrappers.RenderCollection(
        gym.make("ri_gym/DiagonalWall-v0", render_mode="rgb_array", render_size=160)
    )
    env.reset(seed=0)
    for _ in range(3):
        env.step(0)
    frames = env.render()
    assert len(frames) == 4 and all(f.shape == frames[0].shape for f in frames)


def test_record_video_writes_a_file(tmp_path) -> None:
    env = gym.wrappers.RecordVideo(
        gym.make("ri_gym/DiagonalWall-v0", render_mode="rgb_array", render_size=160),
        str(tmp_path / "videos"),
        episode_trigger=lambda k: True,
    )
    env.reset(seed=0)
    for _ in range(3):
        env.step(0)
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_gymnasium_make_vec(mode: str) -> None:
    envs = gym.make_vec("ri_gym/MultiObstacle-v0", num_envs=2, vectorization_mode=mode)
    obs, info = envs.reset(seed=0)
    assert obs.shape == (2, *envs.single_observation_space.shape)
    for _ in range(5):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
    assert rew.shape == (2,) and "bits" in info
    envs.close()


@pytest.mark.parametrize("kind", ["dummy", "subproc"])
@pytest.mark.slow
def test_sb3_vec_envs(kind: str) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = DummyVecEnv if kind == "dummy" else SubprocVecEnv
    # "module:id" makes fresh worker processes import ri_gym (and so register its ids)
    venv = make_vec_env("ri_gym:ri_gym/DiagonalWall-v0", n_envs=2, seed=0, vec_env_cls=cls)
    obs = venv.reset()
    for _ in range(5):
        obs, rew, done, infos = venv.step(np.array([0, 5]))
    assert obs.shape == (2, *venv.observation_space.shape) and len(infos) == 2
    venv.close()
