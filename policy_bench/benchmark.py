"""The benchmark: every policy on the same seeds, compared with RI-RRT*, with CIs.

:func:`evaluate_spec` evaluates one policy (``ri-gym evaluate``); :func:`run_benchmark`
runs a :class:`BenchmarkConfig` (``ri-gym benchmark``): it checks every argument first
(env ids, specs, model files and their spaces, the Ray address), cuts the work into
cells (policy x env x alpha x seed chunk), runs them on the local or the Ray backend,
and returns the results that :mod:`ri_gym.policy_bench.report` writes. The same config gives
the same numbers on either backend: only the columns whose names contain ``seconds``
depend on timing.

The default suite (:func:`default_config`): the three paper scenarios and random maps;
``rrt``, ``rrt-replan``, the four heuristics and whatever zoo models exist
(``training/zoo/<EnvName>/<algo>.zip``) at each env's registered alpha, plus RI-RRT* and
the learned policies at ``alpha`` in :data:`TRADEOFF_ALPHAS` for the trade-off figure,
plus the generalisation report when the zoo holds ``RandomObstacles/ppo.zip``.
"""

from __future__ import annotations

import contextlib
import platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ri_gym.policy_bench.harness import (
    Cell,
    CellResult,
    alpha_text,
    env_kwargs_for,
    run_cell,
    split_seeds,
)
from ri_gym.policy_bench.specs import (
    PolicySpec,
    SpecError,
    check_env_fit,
    parse_specs,
    resolve_env_id,
    zoo_specs,
)
from ri_gym.policy_bench.stats import cost_ratio, paired_comparison, summarise

__all__ = [
    "BASELINE",
    "DEFAULT_ENVS",
    "DEFAULT_POLICIES",
    "HELD_OUT_SEED",
    "TRADEOFF_ALPHAS",
    "BenchmarkConfig",
    "default_config",
    "default_zoo",
    "evaluate_spec",
    "paired_differences",
    "result_row",
    "run_benchmark",
    "run_cells",
]

DEFAULT_ENVS: tuple[str, ...] = (
    "ri_gym/Corridor1D-v0",
    "ri_gym/DiagonalWall-v0",
    "ri_gym/MultiObstacle-v0",
    "ri_gym/RandomObstacles-v0",
)
DEFAULT_POLICIES: tuple[str, ...] = (
    "rrt", "rrt-replan", "never", "always", "periodic:5", "threshold:2",
)
#: The kind of policy every other is compared with, on paired seeds (the first ``rrt``
#: or ``rrt:N`` spec of a benchmark).
BASELINE = "rrt"
TRADEOFF_ALPHAS: tuple[float, ...] = (0.0, 0.1, 0.3, 1.0)
#: Reset seeds of the generalisation report start here: keep training seeds below it.
HELD_OUT_SEED = 1_000_000
#: The zoo's generalist (relative to the zoo folder).
GENERALIST = Path("RandomObstacles") / "ppo.zip"
GENERALISATION_ENV = "ri_gym/RandomObstacles-v0"

#: Episodes per env: (full, quick); random maps re-plan RI-RRT* per episode.
EPISODES: dict[str, tuple[int, int]] = {
    "ri_gym/Corridor1D-v0": (100, 12),
    "ri_gym/DiagonalWall-v0": (100, 12),
    "ri_gym/MultiObstacle-v0": (100, 12),
    "ri_gym/RandomObstacles-v0": (30, 6),
}
DEFAULT_EPISODES = (100, 12)


def default_zoo() -> Path:
    """``zoo/`` of the installed ``ri_gym.training`` package (found, not imported)."""
    import importlib.util

    spec = importlib.util.find_spec("ri_gym.training")
    assert spec is not None and spec.submodule_search_locations, "ri_gym.training is missing"
    return Path(next(iter(spec.submodule_search_locations))) / "zoo"


def registered_alpha(env_id: str) -> float:
    """The alpha an id is registered with."""
    from ri_gym.envs import ENV_SPECS

    return float(ENV_SPECS[env_id][1].get("alpha", 0.1))


def draws_alpha(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> bool:
    """Whether ``env_id`` (with ``env_kwargs``) draws ``alpha`` at every reset (RandomTasks).

    >>> draws_alpha("ri_gym/RandomTasks-v0"), draws_alpha("ri_gym/MultiObstacle-v0")
    (True, False)
    """
    from ri_gym.envs import ENV_SPECS, EnvConfig

    kwargs = {**ENV_SPECS[env_id][1], **dict(env_kwargs or {})}
    return EnvConfig.from_kwargs(kwargs).alpha_range() is not None


@dataclass(frozen=True)
class BenchmarkConfig:
    """What ``ri-gym benchmark`` runs.

    Attributes:
        envs: Env ids (or short names).
        policies: Policy specs (see :mod:`ri_gym.policy_bench.specs`).
        episodes: Episodes per env (``None``: per env, :data:`EPISODES`).
        seed: Episode ``k`` uses reset seed ``seed + k``, for every policy.
        alphas: Alphas every policy runs at (``None``: each env's registered alpha, and
            the trade-off sweep).
        tradeoff_alphas: Extra alphas for RI-RRT* and the learned policies (only when
            ``alphas`` is ``None``).
        zoo: Folder of the model zoo; its models for each env join the policies
            (``None``: none).
        generalisation: Run the generalisation report when the zoo has the generalist.
        backend: ``"local"`` or ``"ray"``.
        ray_address: Address of a Ray cluster to join (``None``: start a local Ray).
        chunk: Seeds per cell (the unit of a Ray task).
        quick: The small budget of ``--quick``.
        command: The command line, recorded in ``results.json``.
        env_kwargs: ``gymnasium.make`` keyword arguments for every env (``--env-kwargs``,
            ``--map``).
    """

    envs: tuple[str, ...] = DEFAULT_ENVS
    policies: tuple[str, ...] = DEFAULT_POLICIES
    episodes: int | None = None
    seed: int = 0
    alphas: tuple[float, ...] | None = None
    tradeoff_alphas: tuple[float, ...] = TRADEOFF_ALPHAS
    zoo: Path | None = None
    generalisation: bool = True
    backend: str = "local"
    ray_address: str | None = None
    chunk: int = 25
    quick: bool = False
    command: str = ""
    env_kwargs: dict[str, Any] | None = None

    def episodes_for(self, env_id: str) -> int:
        """Episodes on ``env_id``."""
        if self.episodes is not None:
            return self.episodes
        full, quick = EPISODES.get(env_id, DEFAULT_EPISODES)
        return quick if self.quick else full


def default_config(**overrides: Any) -> BenchmarkConfig:
    """The default suite (with the zoo), changed by ``overrides``."""
    return replace(BenchmarkConfig(zoo=default_zoo()), **overrides)


@dataclass
class Plan:
    """The checked work of a benchmark: specs per env and the cells."""

    envs: list[str]
    specs: dict[str, list[PolicySpec]]
    cells: list[Cell]
    generalist: PolicySpec | None = None
    generalisation_baseline: str | None = None
    described: dict[str, Any] = field(default_factory=dict)


def _check_alpha(a: float) -> float:
    from ri_gym.information import check_alpha

    try:
        return check_alpha(a)
    except ValueError as exc:
        raise SpecError(str(exc)) from None


def plan_benchmark(config: BenchmarkConfig) -> Plan:
    """Check every argument and build the cells; nothing runs yet.

    Raises:
        SpecError: On an unknown env or spec, a missing or corrupt model file, a model
            whose spaces do not fit an env, or bad counts.
        ValueError: On bad env keyword arguments.
    """
    if config.episodes is not None and config.episodes < 1:
        raise SpecError(f"--episodes must be >= 1, got {config.episodes}")
    if config.chunk < 1:
        raise SpecError(f"the chunk size must be >= 1, got {config.chunk}")
    if config.backend not in ("local", "ray"):
        raise SpecError(f"unknown backend {config.backend!r} (local or ray)")
    if not config.envs:
        raise SpecError("no envs to run")
    envs = list(dict.fromkeys(resolve_env_id(e) for e in config.envs))
    user = dict(config.env_kwargs or {})
    user_items = tuple(sorted(user.items()))
    base = parse_specs(config.policies)
    alphas = None if config.alphas is None else [_check_alpha(a) for a in config.alphas]
    tradeoff = [_check_alpha(a) for a in config.tradeoff_alphas]
    specs: dict[str, list[PolicySpec]] = {}
    cells: list[Cell] = []
    described: dict[str, Any] = {}
    for env_id in envs:
        env_specs = list(base)
        if config.zoo is not None:
            names = {s.name for s in env_specs}
            env_specs += [s for s in zoo_specs(config.zoo, env_id) if s.name not in names]
        if not env_specs:
            raise SpecError("no policies to run")
        specs[env_id] = env_specs
        main: list[float | None]
        if draws_alpha(env_id, user):  # every episode its own alpha: no sweep
            if alphas is not None:
                raise SpecError(f"{env_id} draws alpha at every reset, so --alpha would not "
                                "hold; pin it with --env-kwargs "
                                "'random_map={preset: tasks, alpha: [A, A]}'")
            main, extra = [None], []
        else:
            main = list(alphas) if alphas is not None else [registered_alpha(env_id)]
            extra = [] if alphas is not None else [a for a in tradeoff if a not in main]
        n = config.episodes_for(env_id)
        chunks = split_seeds(config.seed, n, config.chunk)
        baseline = next((s.name for s in env_specs if s.kind == BASELINE), None)
        described[env_id] = {"episodes": n, "alphas": main, "tradeoff_alphas": extra,
                             "baseline": baseline,
                             "policies": [s.describe(env_id) for s in env_specs]}
        for spec in env_specs:
            for a in main:
                check_env_fit(spec, env_id, env_kwargs_for(spec, a, user))
            spec_alphas = list(main)
            if spec.name == baseline or spec.learned:
                spec_alphas += extra
            for a in spec_alphas:
                for seeds in chunks:
                    cells.append(Cell(env_id, a, spec, seeds, trajectory_seed=config.seed,
                                      env_kwargs=user_items))
    generalist, gen_baseline = None, None
    if config.generalisation and config.zoo is not None and GENERALISATION_ENV in envs:
        path = Path(config.zoo) / GENERALIST
        if path.is_file():
            from ri_gym.policy_bench.specs import parse_spec

            generalist = replace(parse_spec(str(path)), name="generalist")
            rrt = next((s for s in specs[GENERALISATION_ENV] if s.kind == BASELINE),
                       parse_spec(BASELINE))
            gen_baseline = rrt.name
            check_env_fit(generalist, GENERALISATION_ENV, env_kwargs_for(generalist, None))
            n = config.episodes_for(GENERALISATION_ENV)
            for spec in (generalist, rrt):
                for seeds in split_seeds(HELD_OUT_SEED + config.seed, n, config.chunk):
                    cells.append(Cell(GENERALISATION_ENV, None, spec, seeds,
                                      group="generalisation"))
    return Plan(envs, specs, cells, generalist, gen_baseline, described)


def _sorted_records(results: Sequence[CellResult]) -> list[dict[str, Any]]:
    return sorted(
        (r for res in results for r in res.records), key=lambda r: int(r["seed"])
    )


def _group(results: Sequence[CellResult]) -> dict[tuple[str, str, float, str], list[Any]]:
    grouped: dict[tuple[str, str, float, str], list[CellResult]] = {}
    for res in results:
        c = res.cell
        grouped.setdefault((c.group, c.env_id, res.alpha, c.spec.name), []).append(res)
    return grouped


def result_row(key: tuple[str, str, float, str], spec: PolicySpec,
               records: Sequence[dict[str, Any]],
               baseline: Sequence[dict[str, Any]] | None = None) -> dict[str, Any]:
    """One row of results: the ids, the metrics and the paired comparison.

    ``key`` is ``(group, env, alpha, policy)``; the metrics summarise ``records``; given the
    baseline's records on the same seeds, the row also compares with them seed by seed.
    """
    group, env_id, alpha, name = key
    row: dict[str, Any] = {"group": group, "env": env_id, "alpha": alpha,
                           "policy": name, "spec": spec.text, "kind": spec.kind,
                           # a learned policy acts on alpha only when it observes it
                           "observes_alpha": bool(spec.env_kwargs.get("obs_task", False)),
                           "first_seed": int(records[0]["seed"]),
                           "no_plan_episodes": sum(bool(r["no_plan"]) for r in records)}
    row.update(summarise(records))
    if baseline is not None:
        row.update(paired_comparison(records, baseline))
    return row


def paired_differences(key: tuple[str, str, float, str], records: Sequence[dict[str, Any]],
                       baseline: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The per-seed differences policy - baseline of cost, distance, bits and return."""
    group, env_id, alpha, name = key
    by_seed = {int(r["seed"]): r for r in baseline}
    return {
        "group": group, "env": env_id, "alpha": alpha, "policy": name,
        "seeds": [int(r["seed"]) for r in records],
        **{f"{m}_diff": [float(r[k]) - float(by_seed[int(r["seed"])][k]) for r in records]
           for m, k in (("cost", "cost"), ("distance", "distance"),
                        ("bits", "bits"), ("return", "ret"))},
    }


def assemble(config: BenchmarkConfig, plan: Plan, results: Sequence[CellResult],
             seconds: float) -> dict[str, Any]:
    """Rows, per-episode records, paired differences and trajectories of a run."""
    grouped = _group(results)
    records = {key: _sorted_records(rs) for key, rs in grouped.items()}
    rows: list[dict[str, Any]] = []
    paired: list[dict[str, Any]] = []
    trajectories: dict[str, dict[str, Any]] = {}
    for key in sorted(records, key=lambda k: _row_order(plan, k)):
        group, env_id, alpha, name = key
        recs = records[key]
        spec = next(r.cell.spec for r in grouped[key])
        base_name = (plan.described.get(env_id, {}).get("baseline") if group == "main"
                     else plan.generalisation_baseline)
        base_key = (group, env_id, alpha, str(base_name))
        base = records[base_key] if name != base_key[3] and base_key in records else None
        rows.append(result_row(key, spec, recs, base))
        if base is not None:
            paired.append(paired_differences(key, recs, base))
        for res in grouped[key]:
            if res.trajectory is not None:
                trajectories.setdefault(f"{env_id}|{alpha_text(alpha)}", {})[name] = res.trajectory
    out: dict[str, Any] = {
        "format": "ri-gym-benchmark",
        "version": 1,
        "command": config.command,
        "versions": versions(config.backend),
        "config": {
            "envs": plan.envs, "seed": config.seed, "backend": config.backend,
            "quick": config.quick, "chunk": config.chunk, "per_env": plan.described,
            "baseline": BASELINE,
        },
        "seconds": seconds,
        "rows": rows,
        "paired": paired,
        "records": [{"group": k[0], "env": k[1], "alpha": k[2], "policy": k[3], **r}
                    for k in sorted(records, key=lambda k: _row_order(plan, k))
                    for r in records[k]],
        "trajectories": trajectories,
    }
    gen_key = ("generalisation", GENERALISATION_ENV)
    gen = [k for k in records if k[:2] == gen_key]
    if plan.generalist is not None and gen:
        alpha = gen[0][2]
        model = records[("generalisation", GENERALISATION_ENV, alpha, "generalist")]
        rrt = records[("generalisation", GENERALISATION_ENV, alpha,
                       str(plan.generalisation_baseline))]
        out["generalisation"] = {
            "model": _shown_path(plan.generalist.text, config.zoo),
            "env": GENERALISATION_ENV, "alpha": alpha,
            "baseline": plan.generalisation_baseline,
            "first_seed": int(model[0]["seed"]), "episodes": len(model),
            **cost_ratio(model, rrt),
        }
    return out


def _shown_path(path: str, zoo: Path | None) -> str:
    """A model's path as reports show it: relative to the zoo's parent, never absolute."""
    p = Path(path)
    if zoo is not None:
        with contextlib.suppress(ValueError):
            return str(Path(zoo).name / p.resolve().relative_to(Path(zoo).resolve()))
    return str(p) if not p.is_absolute() else p.name


def _row_order(plan: Plan, key: tuple[str, str, float, str]) -> tuple[Any, ...]:
    group, env_id, alpha, name = key
    names = [s.name for s in plan.specs.get(env_id, [])]
    rank = names.index(name) if name in names else len(names)
    return (0 if group == "main" else 1,
            plan.envs.index(env_id) if env_id in plan.envs else 99, alpha, rank, name)


def versions(backend: str = "local") -> dict[str, str]:
    """Versions of Python and of the packages that shape the numbers."""
    from importlib import metadata

    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for pkg in ("ri-gym", "gymnasium", "numpy", "scipy", "stable-baselines3", "torch",
                "pymunk", *(("ray",) if backend == "ray" else ())):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def run_benchmark(
    config: BenchmarkConfig,
    *,
    on_start: Callable[[int], None] | None = None,
    on_episode: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Check, run and assemble a benchmark (nothing is written here).

    Args:
        config: What to run.
        on_start: Called with the number of episodes once the work is planned.
        on_episode: Called after each episode (progress bars).

    Raises:
        SpecError: On any bad argument, before anything runs.
        ConnectionError: If the Ray address cannot be reached (a ``ValueError`` subclass
            is raised by :mod:`ri_gym.policy_bench.ray_backend`).
    """
    plan = plan_benchmark(config)
    start = time.perf_counter()
    results = run_cells(plan.cells, config.backend, config.ray_address,
                        on_start=on_start, on_episode=on_episode)
    return assemble(config, plan, results, time.perf_counter() - start)


def run_cells(
    cells: Sequence[Cell],
    backend: str = "local",
    ray_address: str | None = None,
    *,
    on_start: Callable[[int], None] | None = None,
    on_episode: Callable[[], None] | None = None,
) -> list[CellResult]:
    """Run cells on the local or the Ray backend; results in the order of the cells.

    Raises:
        ConnectionError: If the Ray address cannot be reached (a ``ValueError`` subclass
            is raised by :mod:`ri_gym.policy_bench.ray_backend`).
    """
    total = sum(len(c.seeds) for c in cells)
    if backend == "ray":
        from ri_gym.policy_bench.ray_backend import run_cells_ray

        runner = run_cells_ray(list(cells), ray_address)  # connects first
        if on_start is not None:
            on_start(total)
        return list(runner(on_episode))
    if on_start is not None:
        on_start(total)
    return [run_cell(c, on_episode) for c in cells]


def evaluate_spec(
    env: str,
    policy: str,
    *,
    episodes: int = 100,
    seed: int = 0,
    alpha: float | None = None,
    on_episode: Callable[[], None] | None = None,
    command: str = "",
    env_kwargs: Mapping[str, Any] | None = None,
    spc: bool = True,
) -> dict[str, Any]:
    """Evaluate one policy spec on one env (``ri-gym evaluate``).

    ``env_kwargs`` (``--env-kwargs``, ``--map``) go to ``gymnasium.make`` beside what the
    policy needs; ``spc=False`` skips the reference plans (``spc`` and ``c_ref`` are
    ``nan``).

    Returns:
        ``{"env", "alpha", "policy", "spec", "episodes", "seed", "metrics", "records",
        "command", "versions"}``; ``metrics`` is :func:`ri_gym.policy_bench.stats.summarise` of
        the records, the same numbers as the policy's benchmark row on the same seeds.

    Raises:
        SpecError: On an unknown env or spec, or a model that does not fit the env.
    """
    if episodes < 1:
        raise SpecError(f"--episodes must be >= 1, got {episodes}")
    env_id = resolve_env_id(env)
    (spec,) = parse_specs([policy])
    a = None if alpha is None else _check_alpha(alpha)
    user = dict(env_kwargs or {})
    check_env_fit(spec, env_id, env_kwargs_for(spec, a, user))
    start = time.perf_counter()
    res = run_cell(Cell(env_id, a, spec, tuple(range(seed, seed + episodes)),
                        env_kwargs=tuple(sorted(user.items())), spc=spc), on_episode)
    return {
        "format": "ri-gym-evaluation",
        "version": 1,
        "command": command,
        "versions": versions(),
        "env": env_id,
        "env_kwargs": user,
        "alpha": res.alpha,
        "policy": spec.name,
        "spec": spec.describe(env_id),
        "episodes": episodes,
        "seed": seed,
        "seconds": time.perf_counter() - start,
        "metrics": {"no_plan_episodes": sum(bool(r["no_plan"]) for r in res.records),
                    **summarise(res.records)},
        "records": res.records,
    }
