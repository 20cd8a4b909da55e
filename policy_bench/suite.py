"""Map suites in the benchmark: every policy on every map of a suite, against RI-RRT*'s best.

``ri-gym benchmark --suite heldout`` (:func:`run_suite`, written by :func:`write_suite_report`)
runs each policy on each map of the suite (:func:`ri_gym.maps.suite_names`) through
``ri_gym/Map-v0`` with ``map="heldout/<name>"``, on the same reset seeds for every policy
(paired: episode ``k`` uses seed ``seed + k`` on every map), at one alpha (default: the
id's registered 0.1), through the benchmark's own cells and backends (one group of
:class:`~ri_gym.policy_bench.harness.Cell` per map). Its rows are the benchmark's rows
plus the map and the comparison with RI-RRT*; ``results.csv`` has :data:`SUITE_COLUMNS`.

**RI-RRT* in its best variant.** The paper's goal lets the planner stop with the robot
outside the goal box (see ``goal_confidence`` in ``docs/benchmark.md``); the confident goal
costs it a little more and arrives far more often, though not on every map. So ``rrt`` runs
twice on each map: planned for the paper's goal (``rrt@paper``) and for the confident goal
``goal_confidence=0.9`` (``rrt@confident``). The variant with the higher arrival rate on
that map (ties: the higher SPC, then the paper's) is the map's ``rrt``: every other policy
is compared with it on paired seeds (ΔSPC, P(improve), the per-seed cost ratio over the
seeds where both succeed) and its cost of successes is the ratio's denominator. The rows
record the choice (``rrt_variant``, ``baseline``). SPC's ``c_ref`` is the usual one: the
paper-goal plan of the map at the expert's budget (:mod:`ri_gym.baselines.reference`).

**Learned policies run with their own settings.** A model runs in the env keyword
arguments of its card (``n_headings``, ``goal_confidence``, later the task observation),
read by the benchmark's one path (:func:`ri_gym.policy_bench.specs.parse_spec`,
:func:`ri_gym.policy_bench.harness.env_kwargs_for`), with the suite map as ``map=``, which
replaces a card's ``random_map``. The default learned policy is the zoo's generalist:
the first of :data:`SUITE_GENERALISTS` that exists (``RandomTasks/ppo.zip`` once it is
trained, ``RandomObstacles/ppo.zip`` until then).

**Time limit.** ``ri_gym/Map-v0`` ends episodes at 400 steps. The step length scales with
the map (``min(diagonal / 40, smallest goal side / 2)``), so a route of ``L`` metres takes
about ``L / step`` steps whatever the map's size: the suite's longest planned routes
(``zigzag``, ``long_walls``, ``maze``) take 65-80 steps, the 20 x 8 m ``hall`` 45. Every
map's route-following heuristic arrives without noise within a quarter of the limit
(``tests/ri_gym/test_heldout_suite.py``), so no map is cut off by the clock.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.policy_bench.benchmark import (
    default_zoo,
    paired_differences,
    registered_alpha,
    result_row,
    run_cells,
    versions,
)
from ri_gym.policy_bench.harness import Cell, CellResult, env_kwargs_for, split_seeds
from ri_gym.policy_bench.report import (
    CSV_COLUMNS,
    finite,
    fmt,
    jsonable,
    policy_table,
    rows_csv,
    write_staged,
)
from ri_gym.policy_bench.specs import (
    PolicySpec,
    SpecError,
    check_env_fit,
    parse_spec,
    parse_specs,
)
from ri_gym.policy_bench.stats import cost_ratio

__all__ = [
    "CONFIDENT_GOAL",
    "SUITE_COLUMNS",
    "SUITE_ENV",
    "SUITE_GENERALISTS",
    "SUITE_POLICIES",
    "TARGETS",
    "SuiteConfig",
    "run_suite",
    "suite_generalist",
    "suite_markdown",
    "write_suite_report",
]

#: The id every suite map runs in.
SUITE_ENV = "ri_gym/Map-v0"
#: The zoo's generalists, preferred first (relative to the zoo folder).
SUITE_GENERALISTS: tuple[Path, ...] = (Path("RandomTasks") / "ppo.zip",
                                       Path("RandomObstacles") / "ppo.zip")
#: The other default policies of a suite (beside RI-RRT*'s two variants and the generalist).
SUITE_POLICIES: tuple[str, ...] = ("never", "always", "periodic:5", "threshold:2")
#: Episodes per map: (full, ``--quick``).
SUITE_EPISODES = (50, 4)
#: The goal confidence RI-RRT*'s confident variant plans for.
CONFIDENT_GOAL = 0.9
#: Issue 18's targets against the planner's best variant, per map: arrival at least the
#: planner's - 5 points, cost of successes at most 1.15x, crashes at most + 5 points.
TARGETS: dict[str, float] = {"arrival_gap_min": -0.05, "cost_ratio_max": 1.15,
                             "collision_gap_max": 0.05}
#: The columns a suite adds to the benchmark's: the map, the comparison with its ``rrt``.
_SUITE_EXTRA = ["map", "rrt_variant", "baseline", "success_cost_ratio", "arrival_gap",
                "collision_gap", "meets_targets", "both_succeeded", "cost_ratio_mean",
                "cost_ratio_mean_low", "cost_ratio_mean_high", "cost_ratio_iqm"]
#: The columns of a suite's results.csv.
SUITE_COLUMNS: list[str] = ["map", *CSV_COLUMNS[:4], *_SUITE_EXTRA[1:], *CSV_COLUMNS[4:]]
#: Env keyword arguments a suite sets itself.
_RESERVED = ("map", "random_map", "goal_confidence")


@dataclass(frozen=True)
class SuiteConfig:
    """What ``ri-gym benchmark --suite`` runs.

    Attributes:
        suite: The suite's name (:func:`ri_gym.maps.suites`).
        maps: Only these of its maps (``"zigzag"`` or ``"heldout/zigzag"``; ``None``: all).
        policies: Policy specs besides RI-RRT* (``None``: the zoo's generalist and
            :data:`SUITE_POLICIES`); an ``rrt``/``rrt:N`` among them sets the planner's
            budget.
        zoo: Where the default generalist is looked up (``None``: ``training/zoo``).
        episodes: Episodes per map (``None``: 50, ``--quick`` 4).
        seed: Episode ``k`` uses reset seed ``seed + k`` on every map, for every policy.
        alpha: The weight of a bit (``None``: ``ri_gym/Map-v0``'s registered alpha).
        confidence: The goal confidence of RI-RRT*'s confident variant.
        backend: ``"local"`` or ``"ray"``.
        ray_address: Address of a Ray cluster to join (``None``: start a local Ray).
        chunk: Seeds per cell (``None``: all of a map's, so each plan is made once).
        quick: The small budget of ``--quick``.
        command: The command line, recorded in ``results.json``.
        env_kwargs: Further ``gymnasium.make`` keyword arguments for every map (not
            ``map``, ``random_map`` or ``goal_confidence``: the suite sets those).
    """

    suite: str = "heldout"
    maps: tuple[str, ...] | None = None
    policies: tuple[str, ...] | None = None
    zoo: Path | None = None
    episodes: int | None = None
    seed: int = 0
    alpha: float | None = None
    confidence: float = CONFIDENT_GOAL
    backend: str = "local"
    ray_address: str | None = None
    chunk: int | None = None
    quick: bool = False
    command: str = ""
    env_kwargs: dict[str, Any] | None = None

    def episodes_per_map(self) -> int:
        """Episodes on each map."""
        if self.episodes is not None:
            return self.episodes
        return SUITE_EPISODES[1] if self.quick else SUITE_EPISODES[0]


@dataclass
class SuitePlan:
    """The checked work of a suite: its maps, the planner's variants, the specs, the cells."""

    maps: list[str]
    variants: tuple[PolicySpec, PolicySpec]
    specs: list[PolicySpec]
    cells: list[Cell]
    alpha: float
    learned: str | None = None
    described: dict[str, Any] = field(default_factory=dict)


def suite_generalist(zoo: str | Path | None = None) -> Path | None:
    """The suite's default learned policy: the first of :data:`SUITE_GENERALISTS` in ``zoo``.

    ``None`` when the zoo holds none of them.
    """
    folder = Path(zoo) if zoo is not None else default_zoo()
    return next((folder / p for p in SUITE_GENERALISTS if (folder / p).is_file()), None)


def _suite_maps(config: SuiteConfig) -> list[str]:
    from ri_gym.maps import MapError, suite_names

    try:
        names = suite_names(config.suite)
    except MapError as exc:
        raise SpecError(str(exc)) from None
    if config.maps is None:
        return names
    chosen = []
    for m in config.maps:
        name = m if m.startswith(f"{config.suite}/") else f"{config.suite}/{m}"
        if name not in names:
            raise SpecError(f"suite {config.suite!r} has no map {m!r} "
                            f"(its maps: {', '.join(n.split('/', 1)[1] for n in names)})")
        chosen.append(name)
    return list(dict.fromkeys(chosen))


def _variants(planner: PolicySpec, confidence: float) -> tuple[PolicySpec, PolicySpec]:
    """RI-RRT* planned for the paper's goal and for the confident goal."""
    paper = replace(planner, name=f"{planner.name}@paper")
    confident = replace(planner, name=f"{planner.name}@confident",
                        env_kwargs={**planner.env_kwargs, "goal_confidence": confidence})
    return paper, confident


def _policies(config: SuiteConfig) -> tuple[PolicySpec, list[PolicySpec], str | None]:
    """The planner's spec, the other specs and the default learned model's path (if used)."""
    learned = None
    if config.policies is None:
        model = suite_generalist(config.zoo)
        texts = list(SUITE_POLICIES)
        specs = parse_specs(texts)
        if model is not None:
            learned = str(model)
            specs.insert(0, replace(parse_spec(learned),
                                    name=f"{model.parent.name}/{model.stem}"))
    else:
        specs = parse_specs(config.policies)
    planners = [s for s in specs if s.kind == "rrt"]
    if len(planners) > 1:
        raise SpecError("give RI-RRT* once (rrt or rrt:N): the suite runs its two goal "
                        "variants itself")
    planner = planners[0] if planners else parse_spec("rrt")
    others = [s for s in specs if s.kind != "rrt"]
    return planner, others, learned


def plan_suite(config: SuiteConfig) -> SuitePlan:
    """Check every argument and build the cells; nothing runs yet.

    Raises:
        SpecError: On an unknown suite or map, a bad spec, a missing or corrupt model file,
            a model whose spaces do not fit the env, bad counts or reserved env keywords.
        ValueError: On bad env keyword arguments.
    """
    n = config.episodes_per_map()
    if n < 1:
        raise SpecError(f"--episodes must be >= 1, got {n}")
    if config.chunk is not None and config.chunk < 1:
        raise SpecError(f"the chunk size must be >= 1, got {config.chunk}")
    if config.backend not in ("local", "ray"):
        raise SpecError(f"unknown backend {config.backend!r} (local or ray)")
    user = dict(config.env_kwargs or {})
    reserved = [k for k in _RESERVED if k in user]
    if reserved:
        raise SpecError(f"--suite sets {', '.join(reserved)} itself (each map, and RI-RRT*'s "
                        "two goals): drop it from --env-kwargs")
    maps = _suite_maps(config)
    from ri_gym.information import check_alpha

    try:
        alpha = check_alpha(registered_alpha(SUITE_ENV) if config.alpha is None
                            else config.alpha)
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    planner, others, learned = _policies(config)
    variants = _variants(planner, config.confidence)
    specs = [*variants, *others]
    chunks = split_seeds(config.seed, n, config.chunk or n)
    cells: list[Cell] = []
    described: dict[str, Any] = {}
    for name in maps:
        kwargs = {**user, "map": name}
        for spec in specs:
            check_env_fit(spec, SUITE_ENV, env_kwargs_for(spec, alpha, kwargs))
            for seeds in chunks:
                cells.append(Cell(SUITE_ENV, alpha, spec, seeds, trajectory_seed=config.seed,
                                  group=name, env_kwargs=tuple(sorted(kwargs.items()))))
        described[name] = _describe_map(name, kwargs)
    return SuitePlan(maps, variants, specs, cells, alpha, learned, described)


def _describe_map(name: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Size, noise, radius, goal, step length and time limit of a suite map in its env."""
    import gymnasium as gym

    env = gym.make(SUITE_ENV, **kwargs)
    try:
        base: Any = env.unwrapped
        m = base.map
        return {"map": name, "size": [float(hi - lo) for lo, hi in m.bounds],
                "W": float(np.max(np.linalg.eigvalsh(m.W))),
                "robot_radius": float(m.robot_radius), "obstacles": len(m.obstacles),
                "goal_size": [float(v) for v in m.goal.max - m.goal.min],
                "step_length": float(base.step_length),
                "time_limit": getattr(env.spec, "max_episode_steps", None)}
    finally:
        env.close()


# ------------------------------------------------------------------ assembly
def _best_variant(rows: dict[str, dict[str, Any]], variants: Sequence[str]) -> str:
    """The variant that arrives more (ties: the higher SPC, then the first, the paper's)."""
    def score(name: str) -> tuple[float, float, int]:
        r = rows[name]
        spc = r.get("spc_mean")
        return (float(r["arrival_rate"]), float(spc) if spc is not None and finite(spc) else -1.0,
                -list(variants).index(name))

    return max(variants, key=score)


def _ratio(a: Any, b: Any) -> float:
    return float(a) / float(b) if finite(a) and finite(b) and float(b) > 0 else math.nan


def _compare(row: dict[str, Any], base: dict[str, Any]) -> dict[str, Any]:
    """A row's standing against its map's ``rrt``: cost ratio, gaps and the targets."""
    out = {"success_cost_ratio": _ratio(row.get("success_cost_mean"),
                                        base.get("success_cost_mean")),
           "arrival_gap": float(row["arrival_rate"]) - float(base["arrival_rate"]),
           "collision_gap": float(row["collision_rate"]) - float(base["collision_rate"])}
    ratio = out["success_cost_ratio"]
    out["meets_targets"] = bool(
        out["arrival_gap"] >= TARGETS["arrival_gap_min"] - 1e-12
        and out["collision_gap"] <= TARGETS["collision_gap_max"] + 1e-12
        and finite(ratio) and ratio <= TARGETS["cost_ratio_max"])
    return out


def assemble_suite(config: SuiteConfig, plan: SuitePlan, results: Sequence[CellResult],
                   seconds: float) -> dict[str, Any]:
    """Rows per map and policy, the choice of RI-RRT*'s variant, the summary over maps."""
    records: dict[tuple[str, str], list[dict[str, Any]]] = {}
    trajectories: dict[str, dict[str, Any]] = {}
    for res in results:
        key = (res.cell.group, res.cell.spec.name)
        records.setdefault(key, []).extend(res.records)
        if res.trajectory is not None:
            trajectories.setdefault(res.cell.group, {})[res.cell.spec.name] = res.trajectory
    for recs in records.values():
        recs.sort(key=lambda r: int(r["seed"]))
    variant_names = [v.name for v in plan.variants]
    rows: list[dict[str, Any]] = []
    paired: list[dict[str, Any]] = []
    chosen: dict[str, str] = {}
    for name in plan.maps:
        plain = {s.name: result_row((name, SUITE_ENV, plan.alpha, s.name), s,
                                    records[(name, s.name)]) for s in plan.variants}
        best = chosen[name] = _best_variant(plain, variant_names)
        base_recs = records[(name, best)]
        for spec in plan.specs:
            row_key = (name, SUITE_ENV, plan.alpha, spec.name)
            recs = records[(name, spec.name)]
            is_base = spec.name == best
            row = result_row(row_key, spec, recs, None if is_base else base_recs)
            row.update({"map": name, "rrt_variant": best, "baseline": is_base})
            if not is_base:
                row.update(_compare(row, plain[best]))
                if spec.name in variant_names:  # the planner's other goal: no target
                    row["meets_targets"] = None
                row.update(cost_ratio(recs, base_recs))
                paired.append({"map": name, **paired_differences(row_key, recs, base_recs)})
            rows.append(row)
    learned_names = [s.name for s in plan.specs if s.learned]
    cfg = {"suite": config.suite, "maps": plan.maps, "env": SUITE_ENV, "alpha": plan.alpha,
           "seed": config.seed, "episodes": config.episodes_per_map(),
           "backend": config.backend, "quick": config.quick, "chunk": config.chunk,
           "confidence": config.confidence, "variants": variant_names,
           "policies": [s.describe(SUITE_ENV) for s in plan.specs],
           "env_kwargs": {s.name: _shown_kwargs(s, plan.alpha, config.env_kwargs)
                          for s in plan.specs}}
    return {
        "format": "ri-gym-benchmark",
        "version": 1,
        "command": config.command,
        "versions": versions(config.backend),
        "config": cfg,
        "seconds": seconds,
        "suite": {"name": config.suite, "maps": [plan.described[m] for m in plan.maps],
                  "rrt_variant": chosen, "learned": plan.learned, "targets": TARGETS,
                  "learned_policies": learned_names,
                  "summary": _summary(rows, plan.maps, [s.name for s in plan.specs],
                                      variant_names)},
        "rows": rows,
        "paired": paired,
        "records": [{"map": k[0], "group": k[0], "env": SUITE_ENV, "alpha": plan.alpha,
                     "policy": k[1], **r} for k in sorted(records) for r in records[k]],
        "trajectories": trajectories,
    }


def _shown_kwargs(spec: PolicySpec, alpha: float, user: dict[str, Any] | None) -> dict[str, Any]:
    """The env keyword arguments a policy runs with on every map (the map left out)."""
    kwargs = env_kwargs_for(spec, alpha, {**(user or {}), "map": "<suite map>"})
    kwargs.pop("map")
    return kwargs


def _summary(rows: Sequence[dict[str, Any]], maps: Sequence[str], names: Sequence[str],
             variants: Sequence[str]) -> list[dict[str, Any]]:
    """Per policy, over the maps: mean arrival, crashes and SPC; cost ratio; targets met.

    ``rrt (best)`` is each map's chosen variant; a variant's own row counts the maps where
    it was chosen. The cost ratio is the geometric mean over the maps where it is defined.
    """
    by_map = {(r["map"], r["policy"]): r for r in rows}
    out = []
    best_rows = [next(r for r in rows if r["map"] == m and r["baseline"]) for m in maps]
    for label, picked in [("rrt (best)", best_rows),
                          *((n, [by_map[(m, n)] for m in maps]) for n in names)]:
        ratios = [r["success_cost_ratio"] for r in picked if finite(r.get("success_cost_ratio"))]
        entry: dict[str, Any] = {
            "policy": label, "maps": len(picked),
            "arrival_mean": float(np.mean([r["arrival_rate"] for r in picked])),
            "success_mean": float(np.mean([r["success_rate"] for r in picked])),
            "collision_mean": float(np.mean([r["collision_rate"] for r in picked])),
            "spc_mean": float(np.mean([r["spc_mean"] for r in picked])),
            "success_cost_ratio_gmean": (float(np.exp(np.mean(np.log(ratios)))) if ratios
                                         else math.nan),
        }
        if label in variants:
            entry["chosen_on"] = sum(bool(r["baseline"]) for r in picked)
        if label != "rrt (best)" and label not in variants:
            compared = [r for r in picked if not r["baseline"]]
            entry["maps_arrival_ok"] = sum(r["arrival_gap"] >= TARGETS["arrival_gap_min"]
                                           - 1e-12 for r in compared)
            entry["maps_cost_ok"] = sum(finite(r["success_cost_ratio"]) and
                                        r["success_cost_ratio"] <= TARGETS["cost_ratio_max"]
                                        for r in compared)
            entry["maps_collision_ok"] = sum(r["collision_gap"] <= TARGETS["collision_gap_max"]
                                             + 1e-12 for r in compared)
            entry["maps_all_ok"] = sum(bool(r["meets_targets"]) for r in compared)
            entry["maps_compared"] = len(compared)
        out.append(entry)
    return out


def run_suite(
    config: SuiteConfig,
    *,
    on_start: Callable[[int], None] | None = None,
    on_episode: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Check, run and assemble a suite (nothing is written here).

    Raises:
        SpecError: On any bad argument, before anything runs.
        ConnectionError: If the Ray address cannot be reached.
    """
    plan = plan_suite(config)
    start = time.perf_counter()
    results = run_cells(plan.cells, config.backend, config.ray_address,
                        on_start=on_start, on_episode=on_episode)
    return assemble_suite(config, plan, results, time.perf_counter() - start)


# -------------------------------------------------------------------- report
def _signed_points(x: Any) -> str:
    return f"{100 * x:+.0f}" if finite(x) else "-"


def _short(name: str) -> str:
    return name.split("/", 1)[-1]


def suite_markdown(results: dict[str, Any], figures: Sequence[str] = ()) -> str:
    """The suite's Markdown report: the summary over maps, the per-map table, one per map."""
    cfg, suite = results["config"], results["suite"]
    lines = [
        f"# ri-gym benchmark: suite `{suite['name']}`",
        "",
        f"`{results.get('command') or 'ri-gym benchmark --suite ' + suite['name']}` "
        f"({cfg['backend']} backend, {results['seconds']:.0f} s): {_maps(cfg['maps'])}, "
        f"{cfg['episodes']} episodes per map, reset seeds {cfg['seed']}-"
        f"{cfg['seed'] + cfg['episodes'] - 1} for every policy (paired), alpha = "
        f"{cfg['alpha']:g}, `{cfg['env']}` with `map=` the suite map. RI-RRT* runs planned "
        f"for the paper's goal (`{cfg['variants'][0]}`) and for the confident goal "
        f"`goal_confidence={cfg['confidence']:g}` (`{cfg['variants'][1]}`); on each map the "
        "one that arrives more is `rrt`, the baseline every other policy is compared with "
        "(Δ, P(improve), × rrt: cost of successes over `rrt`'s). Arrival: the true robot "
        "ended inside the goal box, uncrashed; SPC = arrival · c_ref / max(cost, c_ref). "
        "Targets per map (issue 18): arrival ≥ `rrt`'s − 5 points, cost ≤ "
        f"{TARGETS['cost_ratio_max']:g}× `rrt`'s, crashes ≤ `rrt`'s + 5 points.",
        "",
        "Env keyword arguments of each policy (every map adds `map=`): "
        + "; ".join(f"`{n}`: {_kwargs_text(k)}" for n, k in cfg["env_kwargs"].items()) + ".",
        "",
        f"## Summary over the {_maps(cfg['maps'])}",
        "",
        "| policy | arrival (mean of maps) | success | collision | SPC | × rrt cost (geo. mean) "
        "| maps: arrival ok | cost ok | crashes ok | all targets |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in suite["summary"]:
        if "maps_compared" in s:
            k = s["maps_compared"]
            ok = " | ".join(f"{s[c]}/{k}" for c in ("maps_arrival_ok", "maps_cost_ok",
                                                    "maps_collision_ok", "maps_all_ok"))
        else:
            ok = "- | - | - | -"
        chosen = f" (chosen on {s['chosen_on']})" if "chosen_on" in s else ""
        lines.append(f"| `{s['policy']}`{chosen} | {fmt(s['arrival_mean'], 0, True)} | "
                     f"{fmt(s['success_mean'], 0, True)} | {fmt(s['collision_mean'], 0, True)} | "
                     f"{fmt(s['spc_mean'])} | {fmt(s['success_cost_ratio_gmean'], 3)} | {ok} |")
    lines += ["", "## Per map", "",
              "| map | policy | success | arrival | collision | SPC | cost (successes) | "
              "× rrt | Δarrival (pts) | targets |",
              "|---|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in results["rows"]:
        label = f"`{r['policy']}`" + (" (**rrt**)" if r["baseline"] else "")
        met = r.get("meets_targets")
        targets = "-" if met is None else ("met" if met else "missed")
        lines.append(f"| {_short(r['map'])} | {label} | {fmt(r['success_rate'], 0, True)} | "
                     f"{fmt(r['arrival_rate'], 0, True)} | {fmt(r['collision_rate'], 0, True)} | "
                     f"{fmt(r['spc_mean'])} | {fmt(r['success_cost_mean'])} | "
                     f"{fmt(r.get('success_cost_ratio'), 3)} | "
                     f"{_signed_points(r.get('arrival_gap'))} | {targets} |")
    for m in suite["maps"]:
        name = m["map"]
        rows = [r for r in results["rows"] if r["map"] == name]
        size = " x ".join(f"{v:g}" for v in m["size"])
        lines += ["", f"## {_short(name)} ({size} m, W = {m['W']:g} I, radius "
                  f"{m['robot_radius']:g} m, step {m['step_length']:.3g} m, limit "
                  f"{m['time_limit']} steps): `rrt` = `{suite['rrt_variant'][name]}`", ""]
        lines += policy_table(rows)
        for r in rows:
            if r.get("no_plan_episodes"):
                lines.append(f"\n`{r['policy']}` found no plan in {r['no_plan_episodes']} "
                             "episode(s) (it stood still until the time limit).")
    if figures:
        lines += ["", "## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


def _maps(maps: Sequence[str]) -> str:
    return f"{len(maps)} map{'' if len(maps) == 1 else 's'}"


def _kwargs_text(kwargs: dict[str, Any]) -> str:
    return ", ".join(f"`{k}={v!r}`" for k, v in sorted(kwargs.items())) or "none"


def suite_figures(folder: Path, results: dict[str, Any]) -> list[str]:
    """The suite's figures: the summary over maps, and bars and trajectories per map."""
    from ri_gym.policy_bench.figures import bar_figure, suite_figure, trajectories_png

    suite = results["suite"]
    names = [f"figures/suite_{suite['name']}.png"]
    suite_figure(folder / names[0], results["rows"],
                 f"suite {suite['name']}: arrival and cost of successes against each map's rrt")
    for m in results["config"]["maps"]:
        short = m.replace("/", "_")
        rows = [r for r in results["rows"] if r["map"] == m]
        name = f"figures/bars_{short}.png"
        bar_figure(folder / name, rows, f"{m}, {rows[0]['episodes']} episodes "
                   "(95 % bootstrap CIs)")
        names.append(name)
        names += trajectories_png(folder, short, results["trajectories"].get(m),
                                  f"{m}, seed {results['config']['seed']}")
    return names


def write_suite_report(out: str | Path, results: dict[str, Any], *,
                       figures: bool = True) -> list[Path]:
    """Write results.csv (:data:`SUITE_COLUMNS`), results.json, results.md and the figures.

    All of them or none (:func:`ri_gym.policy_bench.report.write_staged`).

    Returns:
        The paths written.
    """
    import json

    from ri_gym.fileio import atomic_write_text

    def fill(stage: Path) -> list[str]:
        names = suite_figures(stage, results) if figures else []
        results["figures"] = names
        atomic_write_text(stage / "results.csv", rows_csv(results["rows"], SUITE_COLUMNS))
        atomic_write_text(stage / "results.md", suite_markdown(results, names))
        atomic_write_text(stage / "results.json",
                          json.dumps(jsonable(results), indent=1, allow_nan=False) + "\n")
        return ["results.csv", "results.json", "results.md", *names]

    return write_staged(Path(out), fill)
