"""Policy specs: parsing, env keyword arguments, model loading and its one-line errors."""

from __future__ import annotations

import json
import zipfile

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.policy_bench.specs import (
    PolicySpec,
    SpecError,
    check_env_fit,
    load_model,
    parse_spec,
    parse_specs,
    resolve_env_id,
    zoo_specs,
)


@pytest.mark.parametrize(
    "text,kind,name,env_kwargs",
    [
        ("rrt", "rrt", "rrt", {"action_type": "waypoint"}),
        ("rrt:500", "rrt", "rrt:500", {"action_type": "waypoint"}),
        ("rrt-replan", "rrt-replan", "rrt-replan", {"action_type": "waypoint"}),
        ("never", "heuristic", "never", {}),
        ("always", "heuristic", "always", {}),
        ("periodic:5", "heuristic", "periodic:5", {}),
        ("threshold:2", "heuristic", "threshold:2", {}),
        ("threshold:1.5", "heuristic", "threshold:1.5", {}),
    ],
)
def test_builtin_specs(text, kind, name, env_kwargs) -> None:
    spec = parse_spec(text)
    assert (spec.kind, spec.name, spec.env_kwargs) == (kind, name, env_kwargs)
    policy = spec.make("ri_gym/Corridor1D-v0")
    assert callable(policy) and callable(policy.reset)


def test_planner_budgets_per_env() -> None:
    assert parse_spec("rrt").resolved_params("ri_gym/DiagonalWall-v0") == {"nodes": 6000}
    assert parse_spec("rrt:300").resolved_params("ri_gym/DiagonalWall-v0") == {"nodes": 300}
    nodes = parse_spec("rrt-replan:200").resolved_params("ri_gym/Corridor1D-v0")
    assert nodes == {"nodes": 1000, "replan_nodes": 200}


@pytest.mark.parametrize(
    "text,fragment",
    [
        ("nonsense", "unknown policy spec 'nonsense'"),
        ("periodic:0", "must be >= 1"),
        ("periodic:x", "'x' is not an integer"),
        ("threshold:0", "must be > 0"),
        ("rrt:1", "must be >= 2"),
        ("no_such_module_xyz:Policy", "cannot import module 'no_such_module_xyz'"),
        ("json:NoSuchClass", "module 'json' has no 'NoSuchClass'"),
        ("missing_model.zip", "model file 'missing_model.zip' not found"),
    ],
)
def test_bad_specs_are_one_line(text, fragment) -> None:
    with pytest.raises(SpecError) as info:
        parse_spec(text)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_duplicate_names_are_refused() -> None:
    with pytest.raises(SpecError, match="share the name"):
        parse_specs(["never", "never"])


def test_env_ids_resolve() -> None:
    for text in ("ri_gym/MultiObstacle-v0", "MultiObstacle-v0", "MultiObstacle"):
        assert resolve_env_id(text) == "ri_gym/MultiObstacle-v0"
    with pytest.raises(SpecError, match="unknown env 'Nope'"):
        resolve_env_id("Nope")


USER_POLICY = '''
class StayPolicy:
    """Stays in place and never senses."""
    name = "stay"

    def reset(self, view):
        self.action = view.discrete_action(view.n_headings - 1, 0)

    def __call__(self, obs, info):
        return self.action


class Broken:
    def __init__(self):
        raise RuntimeError("no")


class NotAPolicy:
    pass
'''


def test_user_class_spec(tmp_path, monkeypatch) -> None:
    (tmp_path / "my_policies.py").write_text(USER_POLICY)
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = parse_spec("my_policies:StayPolicy")
    assert (spec.kind, spec.name, spec.learned) == ("class", "stay", True)
    check_env_fit(spec, "ri_gym/Corridor1D-v0", {})
    with pytest.raises(SpecError, match="failed: RuntimeError: no"):
        parse_spec("my_policies:Broken").make("ri_gym/Corridor1D-v0")
    with pytest.raises(SpecError, match="is not a policy"):
        parse_spec("my_policies:NotAPolicy").make("ri_gym/Corridor1D-v0")


# ----------------------------------------------------------------- models
def _save_model(path, env_id, algo="PPO"):
    import stable_baselines3 as sb3

    env = gym.make(env_id)
    cls = getattr(sb3, algo)
    kwargs = {"n_steps": 16, "batch_size": 16} if algo == "PPO" else {}
    cls("MlpPolicy", env, seed=0, device="cpu", **kwargs).save(str(path))
    return path


@pytest.fixture(scope="module")
def corridor_ppo(tmp_path_factory):
    return _save_model(tmp_path_factory.mktemp("m") / "ppo.zip", "ri_gym/Corridor1D-v0")


def test_model_spec_reads_the_algorithm_from_the_zip(corridor_ppo) -> None:
    spec = parse_spec(str(corridor_ppo))
    assert (spec.kind, spec.name, spec.params["algo"]) == ("model", "ppo", "ppo")
    model, algo = load_model(corridor_ppo)
    assert algo == "ppo" and type(model).__name__ == "PPO"
    check_env_fit(spec, "ri_gym/Corridor1D-v0", {})


def test_a_sample_suffix_draws_the_models_actions(corridor_ppo) -> None:
    spec = parse_spec(f"{corridor_ppo}@sample")
    assert (spec.kind, spec.name, spec.params["sample"]) == ("model", "ppo@sample", True)
    assert spec.params["path"] == str(corridor_ppo)
    assert spec.make("ri_gym/Corridor1D-v0")._policy.deterministic is False
    assert parse_spec(str(corridor_ppo)).make("ri_gym/Corridor1D-v0")._policy.deterministic
    with pytest.raises(SpecError, match="not found"):
        parse_spec(f"{corridor_ppo.parent / 'missing.zip'}@sample")


def test_a_mask_suffix_acts_over_the_envs_masks_in_either_order_with_sample(corridor_ppo):
    plain = parse_spec(str(corridor_ppo)).make("ri_gym/Corridor1D-v0")._policy
    masked = parse_spec(f"{corridor_ppo}@mask")
    assert (masked.name, masked.params["mask"]) == ("ppo@mask", True)
    assert masked.make("ri_gym/Corridor1D-v0")._policy.masked and not plain.masked
    for text in (f"{corridor_ppo}@mask@sample", f"{corridor_ppo}@sample@mask"):
        both = parse_spec(text)
        assert both.name == "ppo@mask@sample" and both.params["path"] == str(corridor_ppo)
        policy = both.make("ri_gym/Corridor1D-v0")._policy
        assert policy.masked and not policy.deterministic
    with pytest.raises(SpecError, match="not found"):
        parse_spec(f"{corridor_ppo.parent / 'missing.zip'}@mask")


def test_a_shield_suffix_wraps_the_model_in_the_chi2_shield(corridor_ppo) -> None:
    from ri_gym.evaluation.shield import ChiSquareShield

    spec = parse_spec(f"{corridor_ppo}@shield")
    assert (spec.name, spec.params["shield"]) == ("ppo@shield", True)
    policy = spec.make("ri_gym/Corridor1D-v0")
    assert isinstance(policy, ChiSquareShield) and not policy.policy._policy.masked
    both = parse_spec(f"{corridor_ppo}@shield@mask")
    assert both.name == "ppo@mask@shield"
    inner = both.make("ri_gym/Corridor1D-v0").policy
    assert inner._policy.masked
    p = inner.action_probabilities(np.zeros(inner.model.observation_space.shape), None)
    assert p.shape == (inner.model.action_space.n,) and abs(p.sum() - 1) < 1e-6
    check_env_fit(spec, "ri_gym/Corridor1D-v0", {})
    with pytest.raises(SpecError, match="not found"):
        parse_spec(f"{corridor_ppo.parent / 'missing.zip'}@shield")


def test_a_heuristic_behind_the_shield_keeps_its_route_and_stops_crashing() -> None:
    from ri_gym.baselines.heuristics import NeverSense
    from ri_gym.evaluation.rollout import rollout
    from ri_gym.evaluation.shield import ChiSquareShield

    spec = parse_spec("never@shield")
    assert (spec.text, spec.name, spec.kind) == ("never@shield", "never@shield", "heuristic")
    assert spec.params == {"rule": "never", "shield": True}
    assert parse_spec("threshold:2@shield").params == {"rule": "threshold", "margin": 2.0,
                                                        "shield": True}
    env_id = "ri_gym/DiagonalWall-v0"
    shielded = spec.make(env_id)
    assert isinstance(shielded, ChiSquareShield) and isinstance(shielded.policy, NeverSense)
    env = gym.make(env_id, n_headings=16, goal_confidence=0.9)
    plain, behind = [], []
    for seed in range(4):
        plain.append(rollout(env, parse_spec("never").make(env_id), seed))
        behind.append(rollout(env, shielded, seed))
    # the plain route follower cuts the wall's corner and crashes (seeds 0 and 1) ...
    assert sum(r.collision for r in plain) >= 2
    # ... behind the shield it senses before the corner instead, and arrives
    assert not any(r.collision for r in behind) and all(r.success for r in behind)
    assert all(b.bits > p.bits for p, b in zip(plain, behind, strict=True))
    with pytest.raises(SpecError, match="unknown policy spec"):
        parse_spec("never@sample")


def test_dqn_is_detected(tmp_path) -> None:
    path = _save_model(tmp_path / "agent.zip", "ri_gym/Corridor1D-v0", "DQN")
    _, algo = load_model(path)
    assert algo == "dqn"


def test_yml_beside_the_zip_names_the_algorithm(tmp_path, corridor_ppo) -> None:
    path = tmp_path / "agent.zip"
    path.write_bytes(corridor_ppo.read_bytes())
    (tmp_path / "agent.yml").write_text("algo: ppo\nname: my-agent\n")
    spec = parse_spec(str(path))
    assert spec.name == "my-agent" and load_model(path)[1] == "ppo"
    (tmp_path / "agent.yml").write_text("algo: dqn\n")
    with pytest.raises(SpecError, match="could not load model .* as dqn"):
        load_model(path)


def test_corrupt_and_foreign_files(tmp_path) -> None:
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip at all")
    with pytest.raises(SpecError, match="corrupt"):
        parse_spec(str(bad))
    foreign = tmp_path / "foreign.zip"
    with zipfile.ZipFile(foreign, "w") as z:
        z.writestr("hello.txt", "hi")
    with pytest.raises(SpecError, match="not a Stable-Baselines3 model"):
        parse_spec(str(foreign))
    truncated = tmp_path / "trunc.zip"
    with zipfile.ZipFile(truncated, "w") as z:
        z.writestr("data", json.dumps({"policy_class": {"__module__": "x"}}))
    with pytest.raises(SpecError, match="could not load model"):
        load_model(truncated)


def test_spaces_that_do_not_fit_are_refused(corridor_ppo) -> None:
    spec = parse_spec(str(corridor_ppo))
    with pytest.raises(SpecError, match=r"expects the observation space Box\(11,\), but "
                       r"ri_gym/MultiObstacle-v0 has Box\(29,\)"):
        check_env_fit(spec, "ri_gym/MultiObstacle-v0", {})


def test_zoo_specs(tmp_path, corridor_ppo) -> None:
    folder = tmp_path / "Corridor1D"
    folder.mkdir()
    (folder / "ppo.zip").write_bytes(corridor_ppo.read_bytes())
    (folder / "ppo.yml").write_text("algo: ppo\n")
    specs = zoo_specs(tmp_path, "ri_gym/Corridor1D-v0")
    assert [s.name for s in specs] == ["ppo"] and isinstance(specs[0], PolicySpec)
    assert zoo_specs(tmp_path, "ri_gym/MultiObstacle-v0") == []
    assert zoo_specs(tmp_path / "none", "ri_gym/Corridor1D-v0") == []


@pytest.mark.slow
def test_the_readme_example_policy_runs(monkeypatch) -> None:
    from pathlib import Path

    from ri_gym.policy_bench.benchmark import evaluate_spec

    examples = Path(__file__).resolve().parents[2] / "docs" / "examples"
    monkeypatch.syspath_prepend(str(examples))
    result = evaluate_spec("MultiObstacle", "my_policy:GreedySense", episodes=3)
    assert result["policy"] == "greedy-sense"
    assert result["metrics"]["success_rate"] == 1.0


def test_a_user_registers_a_spec_kind_in_one_place(tmp_path) -> None:
    """A new kind is one registry entry: parsing, env settings, building, its role."""
    from ri_gym.baselines.heuristics import SenseEveryK
    from ri_gym.policy_bench.specs import (
        SPEC_KINDS,
        PolicySpec,
        SpecKind,
        check_env_fit,
        register_spec_kind,
        role_of,
    )

    def parse(t: str):
        head, sep, tail = t.partition(":")
        if head != "every":
            return None
        if not tail.isdigit():
            raise SpecError(f"policy spec {t!r}: every:K needs an integer K")
        return PolicySpec(t, t, "every", {"n_headings": 8}, {"k": int(tail)})

    kind = SpecKind("every", parse, lambda spec, env_id: SenseEveryK(spec.params["k"]),
                    role="heuristic", form="every:K")
    register_spec_kind(kind)
    try:
        spec = parse_spec("every:3")
        assert (spec.kind, spec.env_kwargs, spec.learned) == ("every", {"n_headings": 8}, False)
        assert isinstance(spec.make("ri_gym/MultiObstacle-v0"), SenseEveryK)
        assert role_of("every") == "heuristic" and role_of("never-registered") == "learned"
        check_env_fit(spec, "ri_gym/MultiObstacle-v0", spec.env_kwargs)
        with pytest.raises(SpecError, match="every:K needs an integer"):
            parse_spec("every:x")
        forms = r"expected rrt, .*every:K, a model .zip, module:Class\)"
        with pytest.raises(SpecError, match=forms):
            parse_spec("nonsense")
        with pytest.raises(ValueError, match="registered already"):
            register_spec_kind(kind)
    finally:
        SPEC_KINDS.pop("every")
    with pytest.raises(SpecError, match="no spec kind 'every' is registered"):
        spec.make("ri_gym/MultiObstacle-v0")
    with pytest.raises(ValueError, match="role must be one of"):
        SpecKind("x", parse, lambda s, e: None, role="oracle")


def test_a_random_tasks_model_takes_its_task_entries_to_any_env(tmp_path) -> None:
    """A model trained on RandomTasks-v0 (obs_task by registration) gets obs_task on every
    env it runs on, and fits a fixed map's env with it (36 entries), not without."""
    path = _save_model(tmp_path / "ppo.zip", "ri_gym/RandomTasks-v0")
    (tmp_path / "ppo.yml").write_text("algo: ppo\nenv_id: ri_gym/RandomTasks-v0\n")
    spec = parse_spec(str(path))
    assert spec.env_kwargs == {"obs_task": True}
    check_env_fit(spec, "ri_gym/MultiObstacle-v0", dict(spec.env_kwargs))
    with pytest.raises(SpecError, match="observation"):
        check_env_fit(spec, "ri_gym/MultiObstacle-v0", {})


def test_a_runs_card_evaluates_on_the_envs_own_tasks_not_its_training_maps(tmp_path) -> None:
    """A run's card lists its training pool (``random_map``, from seed 100,000): a spec of
    the model leaves it out, so ``ri-gym evaluate RUN/best_model.zip`` and the benchmark run
    the env's registered tasks, which training never drew (the zoo's rule)."""
    import gymnasium as gym

    from ri_gym.policy_bench.harness import env_kwargs_for

    path = _save_model(tmp_path / "best_model.zip", "ri_gym/RandomTasks-v0")
    (tmp_path / "best_model.yml").write_text(
        "algo: ppo\nenv_id: ri_gym/RandomTasks-v0\nenv_kwargs:\n  n_headings: 16\n"
        "  random_map: {preset: tasks, pool: 8, pool_start: 100000}\n")
    spec = parse_spec(str(path))
    kwargs = env_kwargs_for(spec, None, {})
    assert kwargs == {"obs_task": True, "n_headings": 16}
    evaluated, trained = (gym.make("ri_gym/RandomTasks-v0", **kw) for kw in (
        kwargs, {**kwargs, "random_map": {"preset": "tasks", "pool": 8, "pool_start": 100000}}))
    try:
        evaluated.reset(seed=0)
        trained.reset(seed=0)
        assert evaluated.unwrapped.map.fingerprint() != trained.unwrapped.map.fingerprint()
    finally:
        evaluated.close()
        trained.close()
