"""The yardstick: arrival, SPC against c_ref, and which rows the report may bold."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import pytest

from ri_gym.baselines.reference import episode_spc, reference_cost, reference_nodes
from ri_gym.evaluation.metrics import arrival, spc
from ri_gym.policy_bench.report import boldable, policy_table


def episode(arrived: bool, cost: float, collision: bool = False) -> dict:
    return {"arrival": arrival(arrived, collision), "cost": cost}


@pytest.mark.parametrize(("rec", "c_ref", "expected"), [
    (episode(True, 8.0), 8.0, 1.0),            # at the reference cost
    (episode(True, 16.0), 8.0, 0.5),           # twice the reference cost
    (episode(True, 6.0), 8.0, 1.0),            # cheaper than the reference: capped at 1
    (episode(False, 3.0), 8.0, 0.0),           # the robot is not in the box
    (episode(True, 2.0, collision=True), 8.0, 0.0),  # a crash, even one ending in the box
])
def test_spc_of_hand_made_episodes(rec: dict, c_ref: float, expected: float) -> None:
    assert episode_spc(rec, c_ref) == pytest.approx(expected)


def test_spc_rejects_a_bad_reference_and_falls_back_without_a_plan() -> None:
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="c_ref"):
            spc(True, 1.0, bad)
    with pytest.raises(ValueError, match="cost"):
        spc(True, math.nan, 1.0)
    assert episode_spc(episode(True, 5.0), math.nan) == 1.0
    assert episode_spc(episode(False, 5.0), math.nan) == 0.0


def _row(policy: str, success: float, collision: float, spc_mean: float, n: int = 100) -> dict:
    half = 1.96 * math.sqrt(max(success * (1 - success), 1e-9) / n)
    chalf = 1.96 * math.sqrt(max(collision * (1 - collision), 1e-9) / n)
    return {"policy": policy, "success_rate": success, "success_rate_low": success - half,
            "success_rate_high": success + half, "collision_rate": collision,
            "collision_rate_low": max(0.0, collision - chalf),
            "collision_rate_high": collision + chalf if collision else 0.0,
            "spc_mean": spc_mean, "success_cost_mean": 7.0 + spc_mean}


def test_a_crashing_policy_is_never_bolded() -> None:
    # the DiagonalWall case: rrt crashes in 17 % and is cheapest; never is safe and succeeds
    rows = [_row("rrt", 0.83, 0.17, 0.9), _row("never", 1.0, 0.0, 0.5),
            _row("always", 1.0, 0.0, 0.4)]
    assert boldable(rows) == [False, True, True]
    table = "\n".join(policy_table(rows))
    rrt_line = next(line for line in table.splitlines() if line.startswith("| `rrt`"))
    assert "**" not in rrt_line
    never_line = next(line for line in table.splitlines() if line.startswith("| `never`"))
    assert never_line.count("**") >= 2  # its SPC is the best of the boldable rows


def test_success_within_the_best_ci_can_be_bolded() -> None:
    rows = [_row("a", 0.95, 0.0, 0.6), _row("b", 0.93, 0.0, 0.8), _row("c", 0.5, 0.0, 0.9)]
    assert boldable(rows) == [True, True, False]


def test_c_ref_of_the_1d_corridor_is_the_analytic_optimum() -> None:
    env = gym.make("ri_gym/Corridor1D-v0")
    env.reset(seed=0)
    # the single wedge: 5 m to the goal's near edge, then one measurement 3.85 -> 0.5
    optimum = 5.0 + 0.5 * math.log2(3.85 / 0.5)
    c_ref = reference_cost(env.unwrapped.map, 1.0, "ri_gym/Corridor1D-v0")
    assert c_ref == pytest.approx(optimum, abs=2e-3)
    assert reference_nodes("ri_gym/Corridor1D-v0") == 2000


@pytest.mark.slow
@pytest.mark.parametrize(("alpha", "yardstick"), [(0.0, 7.550), (0.1, 7.751), (0.3, 7.852)])
def test_c_ref_of_multi_obstacle_is_no_worse_than_the_hand_built_yardsticks(alpha, yardstick):
    env = gym.make("ri_gym/MultiObstacle-v0")
    env.reset(seed=0)
    # the narrow, medium and wide routes of docs/maps.md, best at alpha 0, 0.1 and 0.3
    assert reference_cost(env.unwrapped.map, alpha, "ri_gym/MultiObstacle-v0") <= yardstick


@pytest.mark.slow
def test_c_ref_never_decreases_with_alpha() -> None:
    # every reference plan is valid at every alpha: the cheapest one re-costed is monotone
    env = gym.make("ri_gym/MultiObstacle-v0")
    env.reset(seed=0)
    costs = [reference_cost(env.unwrapped.map, a, "ri_gym/MultiObstacle-v0")
             for a in (0.0, 0.1, 0.3, 1.0)]
    assert costs == sorted(costs)


@pytest.mark.slow
def test_c_ref_is_one_yardstick_whatever_the_goal_confidence() -> None:
    paper = gym.make("ri_gym/MultiObstacle-v0")
    sure = gym.make("ri_gym/MultiObstacle-v0", goal_confidence=0.9)
    paper.reset(seed=0)
    sure.reset(seed=0)
    assert sure.unwrapped.map.goal.confidence == 0.9
    assert reference_cost(sure.unwrapped.map, 0.1, "ri_gym/MultiObstacle-v0") == \
        reference_cost(paper.unwrapped.map, 0.1, "ri_gym/MultiObstacle-v0")


@pytest.mark.slow
def test_c_ref_is_never_above_the_experts_own_plan() -> None:
    from ri_gym.baselines.expert import expert_nodes
    from ri_gym.baselines.rrt import plan_path

    env = gym.make("ri_gym/MultiObstacle-v0")
    env.reset(seed=0)
    m = env.unwrapped.map
    expert = plan_path(m, alpha=0.1, nodes=expert_nodes("ri_gym/MultiObstacle-v0"), seed=0)
    assert reference_cost(m, 0.1, "ri_gym/MultiObstacle-v0") <= expert.cost + 1e-12


@pytest.mark.slow
def test_the_stored_reference_table_is_what_the_planner_plans_today() -> None:
    # benchmarks/reference_costs.py --write re-plans it; a planner change must re-run that
    import importlib.util
    import json

    from ri_gym.baselines.reference import TABLE_FILE

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "reference_costs.py"
    spec = importlib.util.spec_from_file_location("reference_costs", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.planned_table() == json.loads(TABLE_FILE.read_text())


def test_fixed_maps_read_the_stored_table_without_planning(monkeypatch) -> None:
    import ri_gym.baselines.reference as reference

    def no_planning(*args, **kwargs):
        raise AssertionError("planned")

    monkeypatch.setattr(reference, "_plan_terms", no_planning)
    for env_id in reference.REFERENCE_NODES:
        env = gym.make(env_id, goal_confidence=0.9) if env_id != "ri_gym/Corridor1D-v0" \
            else gym.make(env_id)
        env.reset(seed=0)
        for alpha in reference.REFERENCE_ALPHAS:
            assert reference.reference_cost(env.unwrapped.map, alpha, env_id) > 0
