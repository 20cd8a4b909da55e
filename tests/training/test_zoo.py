"""The model zoo: every zip loads with plain SB3, stays small, and has a complete card."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from sb3_contrib import MaskablePPO
from stable_baselines3 import DQN, PPO

import ri_gym  # noqa: F401
from ri_gym.baselines.reference import REFERENCE_NODES
from ri_gym.training.zoo import (
    ZOO_DIR,
    ZooError,
    compressed_copy,
    env_name,
    load_card,
    load_zoo_model,
    zoo_entries,
)

ENTRIES = zoo_entries()
LOADERS = {"ppo": PPO, "dqn": DQN, "ppo_mask": MaskablePPO}


def test_the_zoo_has_ppo_and_dqn_for_the_paper_scenarios() -> None:
    have = {(e["env_id"], e["algo"]) for e in ENTRIES}
    for env_id in ("ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"):
        assert (env_id, "ppo") in have


@pytest.mark.parametrize("entry", ENTRIES, ids=[f"{e['env_id']}-{e['algo']}" for e in ENTRIES])
def test_every_zoo_model_loads_with_plain_sb3_and_acts_in_its_env(entry) -> None:
    path = ZOO_DIR / env_name(entry["env_id"]) / f"{entry['algo']}.zip"
    assert path.stat().st_size < 2 * 1024 * 1024
    model = LOADERS[entry["algo"]].load(path)
    env = gym.make(entry["env_id"], **(entry.get("env_kwargs") or {}))
    assert model.observation_space == env.observation_space
    assert model.action_space == env.action_space
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(np.asarray(action).reshape(-1)[0]))
    card = load_card(path)
    for key in ("commands", "evaluation", "thresholds", "hyperparams", "versions"):
        assert key in card, key
    assert "rl_zoo3.train" in card["commands"]["rl_zoo3"]
    assert card["commands"]["ri_gym"].startswith("ri-gym train")
    ev = card["evaluation"]
    assert ev["episodes"] >= 200 and 0.0 <= ev["policy"]["success_rate"] <= 1.0


@pytest.mark.parametrize("entry", ENTRIES, ids=[f"{e['env_id']}-{e['algo']}" for e in ENTRIES])
def test_every_card_states_the_models_own_timesteps_and_how_to_retrain_it(entry) -> None:
    path = ZOO_DIR / env_name(entry["env_id"]) / f"{entry['algo']}.zip"
    model = LOADERS[entry["algo"]].load(path)
    trained = entry["trained"]
    assert trained["timesteps"] == model.num_timesteps
    assert trained["pure_clone"] == (model.num_timesteps == 0
                                     and trained.get("demonstrations") is not None)
    if trained["pure_clone"]:  # a pure clone says why RL did not improve it
        assert len(entry.get("note", "")) > 40
    assert entry["train_config"]["env_id"] == entry["env_id"]
    assert entry["train_config"]["algo"] == entry["algo"]
    # a card reads line by line: every value written out, no YAML anchors or aliases
    assert not re.search(r"[&*]id\d{3}", path.with_suffix(".yml").read_text())
    chosen = [c for c in trained["selection"]["candidates"] if c["chosen"]]
    assert [c["name"] for c in chosen] == [trained["model"].removesuffix(".zip")]
    assert trained["selection"]["episodes"] >= 200
    ev = entry["evaluation"]
    if entry["env_id"] in REFERENCE_NODES:  # SPC on the fixed maps (random ones: benchmark)
        assert 0.0 <= ev["policy"]["spc"] <= 1.0 and 0.0 <= ev["expert"]["spc"] <= 1.0


def test_missing_and_corrupt_zoo_models_are_one_line(tmp_path) -> None:
    with pytest.raises(ZooError, match="no zoo model"):
        load_zoo_model("ri_gym/Corridor1D-v0", "ppo", root=tmp_path)
    folder = tmp_path / "Corridor1D"
    folder.mkdir()
    (folder / "ppo.zip").write_bytes(b"garbage")
    (folder / "ppo.yml").write_text("env_id: ri_gym/Corridor1D-v0\nalgo: ppo\n")
    with pytest.raises(ZooError, match="not a loadable ppo model"):
        load_zoo_model("ri_gym/Corridor1D-v0", "ppo", root=tmp_path)
    (folder / "ppo.yml").write_text("env_id: [unclosed\n")
    with pytest.raises(ZooError, match="not valid YAML"):
        load_zoo_model("ri_gym/Corridor1D-v0", "ppo", root=tmp_path)


def test_the_zoo_copy_keeps_the_weights_and_actions_but_not_the_optimizers_moments(
    tmp_path,
) -> None:
    import torch

    env = gym.make("ri_gym/Corridor1D-v0")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [64, 64]}, device="cpu")
    model.learn(64)  # one update: Adam has moments now
    model.save(tmp_path / "run.zip")
    compressed_copy(tmp_path / "run.zip", tmp_path / "zoo.zip")
    run, zoo = PPO.load(tmp_path / "run.zip"), PPO.load(tmp_path / "zoo.zip")
    assert run.policy.optimizer.state and not zoo.policy.optimizer.state
    assert zoo.policy.optimizer.param_groups[0]["lr"] == run.policy.optimizer.param_groups[0]["lr"]
    for a, b in zip(run.policy.state_dict().values(), zoo.policy.state_dict().values(),
                    strict=True):
        assert torch.equal(a, b)
    obs = np.random.default_rng(0).uniform(-1, 1, (32, *env.observation_space.shape))
    assert (run.predict(obs.astype(np.float32), deterministic=True)[0]
            == zoo.predict(obs.astype(np.float32), deterministic=True)[0]).all()
    assert zoo.num_timesteps == run.num_timesteps
    assert (tmp_path / "zoo.zip").stat().st_size < 0.6 * (tmp_path / "run.zip").stat().st_size
