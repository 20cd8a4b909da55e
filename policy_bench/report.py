"""The benchmark's files: results.csv, results.json, results.md and the figures.

:func:`write_report` writes everything into a hidden staging folder beside the output
folder (each file itself with :func:`ri_gym.fileio.atomic_write`), then moves the files
into place, each with an atomic ``os.replace``. A run that fails or is interrupted
before that leaves no file behind, and a reader never sees a half-written one.

``results.csv`` has one row per ``(group, env, alpha, policy)``: ``group`` is ``main``
(the suite, trade-off alphas included) or ``generalisation`` (held-out random maps).
Every timing column's name contains ``seconds``; no other column depends on timing.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ri_gym.fileio import atomic_write_text
from ri_gym.policy_bench.harness import alpha_text
from ri_gym.policy_bench.specs import role_of
from ri_gym.policy_bench.stats import PAIRED_METRICS, RATE_METRICS, VALUE_METRICS

__all__ = ["CSV_COLUMNS", "boldable", "finite", "fmt", "headline_table", "jsonable",
           "policy_table", "results_markdown", "rows_csv", "write_report", "write_staged"]

ID_COLUMNS = ["group", "env", "alpha", "policy", "spec", "kind", "first_seed", "episodes",
              "no_plan_episodes"]


def _metric_columns() -> list[str]:
    cols: list[str] = []
    for prefix, _ in RATE_METRICS:
        cols += [f"{prefix}_rate", f"{prefix}_rate_low", f"{prefix}_rate_high"]
    for prefix, _, _ in VALUE_METRICS:
        cols += [f"{prefix}_{s}" for s in ("mean", "mean_low", "mean_high", "iqm", "iqm_low",
                                           "iqm_high")]
    return cols


def _paired_columns() -> list[str]:
    cols = ["paired_episodes"]
    for prefix, _ in PAIRED_METRICS:
        cols += [f"{prefix}_diff_mean", f"{prefix}_diff_low", f"{prefix}_diff_high"]
    return cols + ["prob_improvement", "prob_improvement_low", "prob_improvement_high"]


#: The columns of results.csv, in order.
CSV_COLUMNS: list[str] = ID_COLUMNS + _metric_columns() + _paired_columns()


def finite(x: Any) -> bool:
    """Whether ``x`` is a finite number (not a bool, ``None`` or ``nan``)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _cell(x: Any) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return ""
    if isinstance(x, float):
        return repr(x)
    return str(x)


def rows_csv(rows: Sequence[dict[str, Any]], columns: Sequence[str] = CSV_COLUMNS) -> str:
    """The rows as CSV text with ``columns`` (:data:`CSV_COLUMNS`; ``nan`` as an empty field)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def jsonable(x: Any) -> Any:
    """``x`` with non-finite floats as ``None`` (strict JSON)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    return x


# ----------------------------------------------------------------- markdown
def fmt(x: Any, digits: int = 2, pct: bool = False) -> str:
    """``x`` with ``digits`` decimals, or as a whole percentage (``pct``); ``-`` if not finite."""
    if not finite(x):
        return "-"
    return f"{100 * x:.0f}%" if pct else f"{x:.{digits}f}"


def _ci(row: dict[str, Any], key: str, low: str, high: str, digits: int = 2,
        pct: bool = False) -> str:
    mid = fmt(row.get(key), digits, pct)
    if mid == "-":
        return mid
    lo, hi = fmt(row.get(low), digits, pct), fmt(row.get(high), digits, pct)
    return mid if lo == "-" else f"{mid} [{lo}, {hi}]"


#: Markdown columns: (header, value key, low key, high key, digits, percent, best).
_MD_COLUMNS: list[tuple[str, str, str, str, int, bool, str | None]] = [
    ("success (belief)", "success_rate", "success_rate_low", "success_rate_high", 0, True,
     "max"),
    ("arrival", "arrival_rate", "arrival_rate_low", "arrival_rate_high", 0, True, "max"),
    ("collision", "collision_rate", "collision_rate_low", "collision_rate_high", 0, True, "min"),
    ("timeout", "timeout_rate", "timeout_rate_low", "timeout_rate_high", 0, True, "min"),
    ("SPC", "spc_mean", "spc_mean_low", "spc_mean_high", 2, False, "max"),
    ("cost (successes)", "success_cost_mean", "success_cost_mean_low",
     "success_cost_mean_high", 2, False, "min"),
    ("return", "return_mean", "return_mean_low", "return_mean_high", 1, False, "max"),
    ("bits", "bits_mean", "bits_mean_low", "bits_mean_high", 1, False, "min"),
    ("senses", "senses_mean", "senses_mean_low", "senses_mean_high", 1, False, "min"),
    ("ΔSPC vs rrt", "spc_diff_mean", "spc_diff_low", "spc_diff_high", 2, False, "max"),
    ("Δreturn vs rrt", "return_diff_mean", "return_diff_low", "return_diff_high", 1, False,
     "max"),
    ("P(improve) vs rrt", "prob_improvement", "prob_improvement_low",
     "prob_improvement_high", 2, False, "max"),
    ("compute s/episode", "policy_seconds_mean", "policy_seconds_mean_low",
     "policy_seconds_mean_high", 3, False, "min"),
]


def boldable(rows: Sequence[dict[str, Any]]) -> list[bool]:
    """Which rows may be bolded: success within the CI of the best, and no more crashes.

    A row qualifies when its success rate is at least the lower CI bound of the best
    success rate, and its collision rate is at most the upper CI bound of the lowest
    collision rate. So a policy that crashes more than the safest one is never bolded,
    however low its cost (a crash ends the episode early and cheaply).
    """
    def get(r: dict[str, Any], key: str, default: float) -> float:
        x = r.get(key)
        return float(x) if x is not None and finite(x) else default

    if not rows:
        return []
    best = max(rows, key=lambda r: get(r, "success_rate", -1.0))
    safest = min(rows, key=lambda r: get(r, "collision_rate", 2.0))
    success_floor = get(best, "success_rate_low", get(best, "success_rate", 0.0))
    crash_ceiling = get(safest, "collision_rate_high", get(safest, "collision_rate", 1.0))
    return [get(r, "success_rate", -1.0) >= success_floor - 1e-12
            and get(r, "collision_rate", 2.0) <= crash_ceiling + 1e-12 for r in rows]


def policy_table(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The lines of a Markdown table of ``rows``, one per policy (CIs; the best in bold)."""
    header = "| policy | " + " | ".join(c[0] for c in _MD_COLUMNS) + " |"
    lines = [header, "|---|" + "---:|" * len(_MD_COLUMNS)]
    eligible = boldable(rows)
    best: dict[str, float] = {}
    for _, key, _, _, digits, pct, rule in _MD_COLUMNS:
        vals = [r[key] for r, ok in zip(rows, eligible, strict=True) if ok and finite(r.get(key))]
        if rule and len(rows) > 1 and vals:
            # compare as displayed, so equal-looking numbers are bold together
            scale = 100 if pct else 1
            shown = [round(scale * v, 0 if pct else digits) for v in vals]
            best[key] = max(shown) if rule == "max" else min(shown)
    for r, ok in zip(rows, eligible, strict=True):
        cells = [f"`{r['policy']}`"]
        for _, key, low, high, digits, pct, _rule in _MD_COLUMNS:
            text = _ci(r, key, low, high, digits, pct)
            if ok and key in best and finite(r.get(key)):
                scale = 100 if pct else 1
                if round(scale * r[key], 0 if pct else digits) == best[key]:
                    text = f"**{text}**"
            cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def headline_table(results: dict[str, Any]) -> str:
    """One compact Markdown table of every env's main rows (the README's headline results).

    Columns: success (belief), arrival, collision, SPC, cost of successes, bits, ΔSPC and
    P(improve) against ``rrt``, compute; generalisation rows last.
    """
    cfg = results["config"]
    lines = ["| env (α, episodes) | policy | success | arrival | collision | SPC | "
             "cost (successes) | bits | ΔSPC vs `rrt` | P(improve) vs `rrt` | compute s |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def row(label: str, r: dict[str, Any]) -> str:
        return (f"| {label} | `{r['policy']}` | "
                f"{_ci(r, 'success_rate', 'success_rate_low', 'success_rate_high', 0, True)} | "
                f"{fmt(r.get('arrival_rate'), 0, True)} | "
                f"{fmt(r.get('collision_rate'), 0, True)} | "
                f"{_ci(r, 'spc_mean', 'spc_mean_low', 'spc_mean_high')} | "
                f"{fmt(r.get('success_cost_mean'))} | {fmt(r.get('bits_mean'), 1)} | "
                f"{_ci(r, 'spc_diff_mean', 'spc_diff_low', 'spc_diff_high')} | "
                f"{fmt(r.get('prob_improvement'))} | {fmt(r.get('policy_seconds_mean'), 3)} |")

    for env_id in cfg["envs"]:
        for alpha in cfg["per_env"][env_id]["alphas"]:
            rows = [r for r in results["rows"] if r["group"] == "main" and r["env"] == env_id
                    and r["alpha"] == alpha]
            for r in rows:
                name = env_id.split('/')[-1].removesuffix('-v0')
                label = f"{name} ({alpha_text(alpha)}, {r['episodes']})"
                lines.append(row(label, r))
    for r in (r for r in results["rows"] if r["group"] == "generalisation"):
        name = r['env'].split('/')[-1].removesuffix('-v0')
        label = f"{name}, held-out maps ({alpha_text(r['alpha'])}, {r['episodes']})"
        lines.append(row(label, r))
    return "\n".join(lines)


def results_markdown(results: dict[str, Any], figures: Sequence[str] = ()) -> str:
    """The Markdown report: a table per env and alpha (CIs; the best in bold)."""
    cfg = results["config"]
    lines = [
        "# ri-gym benchmark",
        "",
        f"`{results.get('command') or 'ri-gym benchmark'}` "
        f"({cfg['backend']} backend, {results['seconds']:.0f} s). Episode k of every policy "
        f"uses reset seed {cfg['seed']} + k (paired). Cells: mean [95 % bootstrap CI]. "
        "success (belief): the belief reached the goal region (the env's termination); "
        "arrival: the true robot ended inside the goal box, uncrashed; "
        "SPC = arrival · c_ref / max(cost, c_ref), c_ref the reference cost of the map and "
        "alpha (RI-RRT*'s planned cost at a fixed budget); cost (successes) averages the "
        "belief successes only; return is what the agent optimises (penalties included). "
        "Δ and P(improve) are against `rrt` on the same seeds (P(improve) = P(return > "
        "rrt's return), ties count half); compute is planning (RI-RRT*) or inference "
        "(learned) time per episode, the only timing column. Bold: the best of a column "
        "among the policies whose success is within the CI of the best and that crash no "
        "more than the safest.",
    ]
    main = [r for r in results["rows"] if r["group"] == "main"]
    for env_id in cfg["envs"]:
        per_env = cfg["per_env"][env_id]
        for alpha in per_env["alphas"]:
            rows = [r for r in main if r["env"] == env_id and r["alpha"] == alpha]
            if not rows:
                continue
            n = rows[0]["episodes"]
            lines += ["", f"## {env_id}, alpha = {alpha_text(alpha)} ({n} episodes)", ""]
            lines += policy_table(rows)
            no_plan = [r for r in rows if r.get("no_plan_episodes")]
            for r in no_plan:
                lines.append(f"\n`{r['policy']}` found no plan in {r['no_plan_episodes']} "
                             "episode(s) (it stood still until the time limit).")
    trade = [r for r in main if r["alpha"] not in cfg["per_env"][r["env"]]["alphas"]]
    if trade:
        lines += ["", "## Trade-off across alpha", "",
                  "The planners act on alpha, and so does a learned policy that observes it "
                  "(`obs_task`, the generalist); any other learned policy has the same "
                  "distance and bits at every alpha and only its cost is re-weighted: its "
                  "rows are marked *fixed* (it acts as trained, at the id's registered "
                  "alpha).", "",
                  "| env | policy | alpha | success | arrival | SPC | distance | bits | cost |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
        keyed = [r for r in main if role_of(r["kind"]) in ("planner", "learned")]
        for r in sorted(keyed, key=lambda r: (cfg["envs"].index(r["env"]), r["policy"],
                                              r["alpha"])):
            fixed = (" (*fixed*)" if role_of(r["kind"]) == "learned"
                     and not r.get("observes_alpha") else "")
            lines.append(
                f"| {r['env'].split('/')[-1]} | `{r['policy']}`{fixed} | {r['alpha']:g} | "
                f"{fmt(r['success_rate'], 0, True)} | {fmt(r.get('arrival_rate'), 0, True)} | "
                f"{fmt(r.get('spc_mean'))} | "
                f"{_ci(r, 'distance_mean', 'distance_mean_low', 'distance_mean_high')} | "
                f"{_ci(r, 'bits_mean', 'bits_mean_low', 'bits_mean_high', 1)} | "
                f"{_ci(r, 'cost_mean', 'cost_mean_low', 'cost_mean_high')} |"
            )
    gen = results.get("generalisation")
    if gen:
        rows = [r for r in results["rows"] if r["group"] == "generalisation"]
        ratio = _ci(gen, "cost_ratio_mean", "cost_ratio_mean_low", "cost_ratio_mean_high", 3)
        lines += ["", "## Generalisation: the zoo generalist against RI-RRT* planned per map",
                  "", f"`{gen['model']}` on {gen['episodes']} held-out random maps (reset "
                  f"seeds from {gen['first_seed']}). Cost ratio = generalist / "
                  f"`{gen['baseline']}` per map, over the {gen['both_succeeded']} maps where "
                  f"both succeeded: **{ratio}** (IQM {fmt(gen.get('cost_ratio_iqm'), 3)}).", ""]
        lines += policy_table(rows)
    else:
        lines += ["", "## Generalisation", "",
                  "No zoo generalist (`training/zoo/RandomObstacles/ppo.zip`): skipped."]
    if figures:
        lines += ["", "## Figures", ""] + [f"![{Path(f).stem}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ writing
def write_staged(out: Path, fill: Callable[[Path], list[str]]) -> list[Path]:
    """Write files into ``out`` through a staging folder: all of them, or none.

    ``fill(stage)`` writes the files into the staging folder and returns their paths
    relative to it; each then moves into ``out`` with an atomic ``os.replace``.

    Returns:
        The paths written.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.staging."))
    try:
        names = fill(stage)
        written = []
        for name in names:
            target = out / name
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / name, target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def write_report(out: str | os.PathLike[str], results: dict[str, Any], *,
                 figures: bool = True) -> list[Path]:
    """Write results.csv, results.json, results.md and the figures into ``out``.

    Returns:
        The paths written.
    """
    out = Path(out)

    def fill(stage: Path) -> list[str]:
        names: list[str] = []
        if figures:
            from ri_gym.policy_bench.figures import benchmark_figures

            names += benchmark_figures(stage, results)
        results["figures"] = names
        atomic_write_text(stage / "results.csv", rows_csv(results["rows"]))
        atomic_write_text(stage / "results.md", results_markdown(results, names))
        atomic_write_text(stage / "results.json",
                          json.dumps(jsonable(results), indent=1, allow_nan=False) + "\n")
        return ["results.csv", "results.json", "results.md", *names]

    return write_staged(out, fill)
