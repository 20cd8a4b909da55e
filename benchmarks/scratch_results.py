r"""Trained runs against RI-RRT* and their clones on held-out seeds: docs/training.md's tables.

For each env, RI-RRT* (``rrt``) runs twice, with the paper's goal and with the confident
goal (``goal_confidence=0.9``), and every run folder's selected model (``best_model.zip``,
else ``model.zip``), or a ``--run`` zip (a zoo model; spec suffixes such as ``@shield`` kept),
runs in the env of its card; all on
reset seeds ``--seed`` .. ``--seed + --episodes - 1`` (paired). Printed: success, arrival,
collision, SPC, cost of successes and bits (mean [95 % bootstrap CI]), and each model's
paired SPC difference to both planners, with its CI. A ``--finetune`` run (clone, then
fine-tuning) also runs its clone (``start_model.zip``) and gets its paired SPC difference
to it; an env with two or more ``--finetune`` runs also gets the recipe's gain, the mean
over its runs of that difference, with a two-level bootstrap CI (runs, then seeds:
``runs_bootstrap_ci``). On maps drawn per episode (``RandomObstacles``) the models run
alone, without SPC: the planners and ``c_ref`` would plan every one of the held-out maps
three times.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/scratch_results.py \\
        --run MultiObstacle=runs/mo_s0 --run MultiObstacle=runs/mo_s1 \\
        --finetune MultiObstacle=runs/ft_mo_s0 --out scratch.json --figures docs/figures
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

from ri_gym.fileio import atomic_write_text
from ri_gym.policy_bench.benchmark import evaluate_spec
from ri_gym.policy_bench.report import jsonable
from ri_gym.policy_bench.specs import resolve_env_id, split_model_suffixes
from ri_gym.policy_bench.stats import paired_comparison, paired_differences, runs_bootstrap_ci

CONFIDENT = {"goal_confidence": 0.9}
#: Ids that draw a new map every episode.
RANDOM_MAPS = ("ri_gym/RandomObstacles-v0",)


def _ci(m: dict[str, Any], key: str, digits: int = 3) -> str:
    mid, lo, hi = m.get(key), m.get(f"{key}_low"), m.get(f"{key}_high")
    if mid is None or mid != mid:
        return "-"
    return f"{mid:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _is_zip(run: Path) -> bool:
    """Whether ``run`` names a model zip (with any spec suffixes, ``ppo.zip@shield``)."""
    return split_model_suffixes(str(run))[0].endswith(".zip")


def _model(run: Path) -> Path:
    """A run folder's selected model (``best_model.zip``, else ``model.zip``), or a zip."""
    if _is_zip(run):
        return run
    best = run / "best_model.zip"
    return best if best.is_file() else run / "model.zip"


def _label(run: Path) -> str:
    """A run folder's name, or a zip's folder, stem and suffixes (``MultiObstacle/ppo@shield``)."""
    if not _is_zip(run):
        return f"`{run.name}`"
    file, suffixes = split_model_suffixes(str(run))
    return f"`{Path(file).parent.name}/{Path(file).stem}{''.join(suffixes)}`"


def _figures(folder: Path, runs: dict[str, list[Path]], finetuned: dict[str, list[Path]],
             out: dict[str, Any]) -> None:
    from ri_gym.training.curves import plot_seed_rows, plot_seeds

    figure_rows = []
    for env_id in out:
        folders = [f for f in runs.get(env_id, []) if not _is_zip(f)]  # curves: runs
        rows = {row["label"]: row["result"]["metrics"] for row in out[env_id]
                if row["label"].startswith("`rrt`")}
        # the planner's best variant (the higher SPC) as the reference line
        label = max(rows, key=lambda k: rows[k]["spc_mean"], default=None)
        m = rows.get(label) if label else None
        refs = None if m is None else {"success_rate": m["success_rate"],
                                       "arrival_rate": m["arrival_rate"], "spc": m["spc_mean"],
                                       "success_cost": m["success_cost_mean"]}
        name = env_id.split("/")[-1].removesuffix("-v0")
        groups = {k: v for k, v in (("PPO from scratch", folders),
                                    ("clone, then PPO fine-tuning", finetuned.get(env_id, [])))
                  if v}
        if not groups:  # zoo zips only: no curves to draw
            continue
        plot_seeds(groups, folder / f"scratch_{name}.png", refs,
                   env_id + (f"; dashed: {label}" if label else ""))
        figure_rows.append((f"{name}\ndashed: {label}" if label else name, groups, refs))
    if len(figure_rows) > 1:  # every env in one figure, a row each (the README's)
        plot_seed_rows(figure_rows, folder / "scratch_all.png")


def main(argv: list[str] | None = None) -> int:
    """Evaluate the runs and the planners; print the Markdown table."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--run", action="append", default=[], metavar="ENV=DIR",
                        help="a run folder, or a model zip with its card beside it (a zoo "
                             "model), and the env it trained on (repeatable)")
    parser.add_argument("--finetune", action="append", default=[], metavar="ENV=DIR",
                        help="a clone-then-fine-tune run (its clone runs too; repeatable)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=920000)
    parser.add_argument("--out", type=Path, default=None, help="write everything as JSON")
    parser.add_argument("--figures", type=Path, default=None, metavar="DIR",
                        help="draw scratch_<Env>.png there: the runs' evaluations over "
                        "timesteps (mean and bootstrap band over seeds), RI-RRT* dashed; "
                        "with two or more envs also scratch_all.png, a row each")
    args = parser.parse_args(argv)
    runs: dict[str, list[Path]] = defaultdict(list)
    finetuned: dict[str, list[Path]] = defaultdict(list)
    for items, into in ((args.run, runs), (args.finetune, finetuned)):
        for item in items:
            env, _, folder = item.partition("=")
            into[resolve_env_id(env)].append(Path(folder))
    kw = {"episodes": args.episodes, "seed": args.seed}
    lines = ["| env | policy | success | arrival | collision | SPC | cost of successes | bits "
             "| ΔSPC vs `rrt` | ΔSPC vs confident `rrt` | ΔSPC vs its clone |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    out: dict[str, Any] = {}
    gains: dict[str, list[Any]] = defaultdict(list)  # per fine-tune run: its SPC - its clone's
    recipes: dict[str, Any] = {}  # per env: the mean gain over its fine-tune runs
    for env_id in dict.fromkeys([*runs, *finetuned]):
        folders = runs.get(env_id, [])
        rows: list[tuple[str, dict[str, Any], Any]] = []
        if env_id in RANDOM_MAPS:
            for folder in folders:
                rows.append((_label(folder), evaluate_spec(env_id, str(_model(folder)),
                                                               spc=False, **kw), None))
        else:
            paper = evaluate_spec(env_id, "rrt", **kw)
            sure = evaluate_spec(env_id, "rrt", env_kwargs=CONFIDENT, **kw)
            rows += [("`rrt` (paper goal)", paper, None), ("`rrt` (confident goal)", sure, None)]
            def paired(res: dict[str, Any], *refs: dict[str, Any] | None) -> tuple[Any, ...]:
                return tuple(None if r is None else paired_comparison(res["records"],
                                                                      r["records"])
                             for r in refs)

            for folder in folders:
                res = evaluate_spec(env_id, str(_model(folder)), **kw)
                rows.append((_label(folder), res, paired(res, paper, sure, None)))
            for folder in finetuned.get(env_id, []):
                clone = evaluate_spec(env_id, str(folder / "start_model.zip"), **kw)
                res = evaluate_spec(env_id, str(_model(folder)), **kw)
                rows.append((f"`{folder.name}` clone", clone, paired(clone, paper, sure, None)))
                rows.append((f"`{folder.name}` fine-tuned", res, paired(res, paper, sure, clone)))
                gains[env_id].append(paired_differences(res["records"], clone["records"]))
        out[env_id] = [{"label": label, "result": res, "paired": pc} for label, res, pc in rows]
        name = env_id.split("/")[-1]
        for label, res, pc in rows:
            m = res["metrics"]
            diffs = ["-", "-", "-"] if pc is None else [
                "-" if p is None else
                f"{p['spc_diff_mean']:.3f} [{p['spc_diff_low']:.3f}, {p['spc_diff_high']:.3f}]"
                for p in pc]
            lines.append(f"| {name} | {label} | {_ci(m, 'success_rate')} | "
                         f"{_ci(m, 'arrival_rate')} | {m['collision_rate']:.3f} | "
                         f"{_ci(m, 'spc_mean')} | {m['success_cost_mean']:.3f} | "
                         f"{m['bits_mean']:.2f} | {diffs[0]} | {diffs[1]} | {diffs[2]} |")
    for env_id, runs_gain in gains.items():
        if len(runs_gain) >= 2:  # the recipe over its training seeds: runs, then episodes
            mean, low, high = runs_bootstrap_ci(runs_gain)
            recipes[env_id] = {"runs": len(runs_gain), "spc_diff_mean": mean,
                               "spc_diff_low": low, "spc_diff_high": high}
            lines.append(f"\n{env_id.split('/')[-1]}: fine-tuned - clone, SPC over "
                         f"{len(runs_gain)} runs: {mean:+.3f} [{low:.3f}, {high:.3f}] "
                         "(two-level bootstrap: runs, then seeds)")
    print("\n".join(lines))
    if args.figures is not None:
        _figures(args.figures, runs, finetuned, out)
    if args.out is not None:
        report = {**out, "recipes": recipes} if recipes else out  # env ids, then the recipes
        atomic_write_text(args.out, json.dumps(jsonable(report), indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
