"""The CI gate: the zoo models and the baselines on fixed seeds against their thresholds.

``python -m pytest -m rollout`` runs only these. Copy this file into your own CI and
replace the gates with your policy's (see the README, "How to gate your policy in CI").
"""

from __future__ import annotations

import pytest

from ri_gym.policy_bench.benchmark import default_zoo
from ri_gym.policy_bench.gates import Gate, baseline_gates, check_gate, zoo_gates

BASELINES = baseline_gates()
ZOO = zoo_gates(default_zoo()) if default_zoo().is_dir() else []


@pytest.mark.rollout
@pytest.mark.parametrize("gate", BASELINES, ids=[g.id for g in BASELINES])
def test_baseline_meets_its_thresholds(gate: Gate) -> None:
    result = check_gate(gate)
    assert result.passed, result.report()


@pytest.mark.rollout
@pytest.mark.parametrize("gate", ZOO, ids=[g.id for g in ZOO])
def test_zoo_model_meets_its_thresholds(gate: Gate) -> None:
    result = check_gate(gate)
    assert result.passed, result.report()


def test_gates_are_well_formed(tmp_path) -> None:
    assert len(BASELINES) >= 8 and all(g.thresholds for g in BASELINES)
    with pytest.raises(ValueError, match="is not min_<column>"):
        check_gate(Gate("ri_gym/Corridor1D-v0", "never", 1, thresholds={"least_cost": 1}))
    failed = check_gate(Gate("ri_gym/Corridor1D-v0", "never", episodes=2,
                             thresholds={"max_cost_mean": 0.0}))
    assert not failed.passed and "cost_mean" in failed.report()


def test_zoo_thresholds_come_from_the_yml(tmp_path) -> None:
    folder = tmp_path / "MultiObstacle"
    folder.mkdir()
    (folder / "ppo.zip").write_bytes(b"")
    (folder / "ppo.yml").write_text(
        "algo: ppo\nthresholds: {episodes: 5, seed: 3, min_success_rate: 0.9}\n")
    (gate,) = zoo_gates(tmp_path)
    assert gate.env == "ri_gym/MultiObstacle-v0" and gate.policy.endswith("ppo.zip")
    assert (gate.episodes, gate.seed, dict(gate.thresholds)) == (5, 3,
                                                                 {"min_success_rate": 0.9})
