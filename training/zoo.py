"""The model zoo: trained agents in ``training/zoo/<EnvName>/<algo>.zip``, a YAML card beside each.

A card (``<algo>.yml``) holds the env id and keyword arguments the model was trained and
must be evaluated with, the resolved hyperparameters, the exact commands that retrain
it (ours and rl-zoo3's), its evaluation against the RI-RRT* expert on held-out seeds,
the thresholds the CI rollout tests hold it to, and the package versions.

Every zip loads with plain SB3 (``PPO.load(path)``); :func:`load_zoo_model` also returns
the card. ``python -m ri_gym.training.zoo export RUN_DIR`` evaluates a finished run's best model
and copies it into the zoo with its card.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path
from typing import Any

import yaml

from ri_gym.fileio import atomic_write, atomic_write_text

__all__ = [
    "ZOO_DIR",
    "ZooError",
    "env_name",
    "export",
    "load_card",
    "load_zoo_model",
    "zoo_entries",
    "zoo_path",
]

#: Where the zoo lives (inside the installed package).
ZOO_DIR = Path(__file__).resolve().parent / "zoo"
#: Held-out evaluation seeds of the cards (training never resets with these).
EVAL_SEED = 1000
#: Episodes the CI rollout gate runs (reset seeds EVAL_SEED ...: a prefix of the evaluation).
CI_EPISODES = 20


class ZooError(ValueError):
    """A missing, corrupt or mismatched zoo model (one line naming the problem)."""


def env_name(env_id: str) -> str:
    """The zoo folder of an env id: ``ri_gym/MultiObstacle-v0`` -> ``MultiObstacle``."""
    return env_id.split("/")[-1].rsplit("-v", 1)[0]


def zoo_path(env_id: str, algo: str, root: Path = ZOO_DIR) -> Path:
    """The zip of a zoo model (it may not exist)."""
    return root / env_name(env_id) / f"{algo}.zip"


def load_card(zip_path: Path) -> dict[str, Any]:
    """The card beside a zoo zip.

    Raises:
        ZooError: If it is missing or not a YAML mapping with ``env_id`` and ``algo``.
    """
    card_path = zip_path.with_suffix(".yml")
    if not card_path.is_file():
        raise ZooError(f"{card_path}: no model card beside {zip_path.name}")
    try:
        card = yaml.safe_load(card_path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ZooError(f"{card_path}: not valid YAML ({' '.join(str(exc).split())})") from None
    if not isinstance(card, dict) or "env_id" not in card or "algo" not in card:
        raise ZooError(f"{card_path}: a model card needs 'env_id' and 'algo'")
    return card


def zoo_entries(root: Path = ZOO_DIR) -> list[dict[str, Any]]:
    """Every model of the zoo: its card plus ``path`` (the zip), sorted by env and algo."""
    out = []
    for zip_path in sorted(root.glob("*/*.zip")):
        card = load_card(zip_path)
        out.append({**card, "path": str(zip_path)})
    return out


def load_zoo_model(env_id: str, algo: str, root: Path = ZOO_DIR) -> tuple[Any, dict[str, Any]]:
    """Load a zoo model with plain SB3 and return it with its card.

    Raises:
        ZooError: If there is no such model, or its file or card is corrupt.
    """
    from rl_zoo3.utils import ALGOS

    path = zoo_path(env_id, algo, root)
    if not path.is_file():
        raise ZooError(f"no zoo model {algo} for {env_id} (looked for {path})")
    card = load_card(path)
    if card["env_id"] != env_id or card["algo"] != algo:
        raise ZooError(f"{path}: its card is for {card['algo']} on {card['env_id']}")
    try:
        model = ALGOS[algo].load(str(path), device="cpu")
    except Exception as exc:  # zipfile, pickle, torch errors: all mean a bad file
        raise ZooError(f"{path}: not a loadable {algo} model ({type(exc).__name__})") from None
    return model, card


def _summary(summary: Any) -> dict[str, float | None]:
    def f(x: float) -> float | None:
        return None if not math.isfinite(x) else round(float(x), 4)

    return {
        "success_rate": f(summary.success_rate),
        "collision_rate": f(summary.collision_rate),
        "timeout_rate": f(summary.timeout_rate),
        "success_cost": f(summary.success_cost),
        "success_bits": f(summary.success_bits),
        "mean_cost": f(summary.mean_cost),
    }


def export(
    run_dir: str | Path,
    episodes: int = 200,
    expert_nodes: int | None = None,
    root: Path = ZOO_DIR,
    progress: bool = True,
) -> Path:
    """Evaluate a run's best model against the expert on held-out seeds; copy it to the zoo.

    Args:
        run_dir: A finished run folder of :func:`ri_gym.training.train.train`.
        episodes: Evaluation episodes (reset seeds ``EVAL_SEED ...``).
        expert_nodes: Planner vertices of the RI-RRT* expert (``None``: per env).
        root: The zoo folder.
        progress: Show progress bars.

    Returns:
        The zoo zip written.
    """
    run = Path(run_dir)
    record = json.loads((run / "train_config.json").read_text())
    cfg, hp = record["config"], record["hyperparams"]
    env_id, algo = cfg["env_id"], cfg["algo"]
    model_path = run / "best_model.zip" if (run / "best_model.zip").is_file() else run / "model.zip"
    from rl_zoo3.utils import ALGOS

    model = ALGOS[algo].load(str(model_path), device="cpu")
    env_kwargs = evaluation_kwargs(hp.get("env_kwargs"))
    evaluation = evaluate_against_expert(model, env_id, env_kwargs, episodes, expert_nodes,
                                         progress, f"zoo {algo} {env_id}")
    summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() \
        else {}
    card = {
        "env_id": env_id,
        "algo": algo,
        "env_kwargs": env_kwargs,
        "trained": {
            "timesteps": summary.get("timesteps"),
            "seed": cfg["seed"],
            "shaping": cfg.get("shaping"),
            "bc_episodes": cfg.get("bc_episodes"),
            "wall_seconds": summary.get("wall_seconds"),
            "model": model_path.name,
        },
        "commands": _commands(cfg, hp, run),
        "evaluation": evaluation,
        **ci_thresholds(model, env_id, env_kwargs),
        "hyperparams": {env_id: hp},
        "versions": record.get("versions", {}),
        "exported": time.strftime("%Y-%m-%d", time.gmtime()),
    }
    target = zoo_path(env_id, algo, root)

    def copy(tmp: str) -> None:
        shutil.copyfile(model_path, tmp)

    atomic_write(target, copy)
    atomic_write_text(target.with_suffix(".yml"), yaml.safe_dump(card, sort_keys=False))
    return target




def evaluate_against_expert(
    model: Any,
    env_id: str,
    env_kwargs: dict[str, Any],
    episodes: int = 200,
    expert_nodes: int | None = None,
    progress: bool = True,
    desc: str = "zoo",
) -> dict[str, Any]:
    """A card's ``evaluation``: the model and the waypoint RI-RRT* expert on the same seeds."""
    from ri_gym.baselines.expert import RIRRTExpert
    from ri_gym.baselines.expert import expert_nodes as nodes_for
    from ri_gym.evaluation import SB3Policy, evaluate

    bar = _bar(progress, 2 * episodes, desc)
    tick = (lambda k, r: bar.update(1)) if bar is not None else None
    learned = evaluate(env_id, SB3Policy(model), episodes, EVAL_SEED, env_kwargs=env_kwargs,
                       callback=tick)
    nodes = expert_nodes or nodes_for(env_id)
    expert = evaluate(env_id, RIRRTExpert(nodes=nodes), episodes, EVAL_SEED,
                      env_kwargs={"action_type": "waypoint"}, callback=tick)
    if bar is not None:
        bar.close()
    ratio = None
    if math.isfinite(learned.success_cost) and math.isfinite(expert.success_cost):
        ratio = round(learned.success_cost / expert.success_cost, 4)
    return {
        "seeds": [EVAL_SEED, EVAL_SEED + episodes - 1],
        "episodes": episodes,
        "noise": True,
        "policy": _summary(learned),
        "expert": {**_summary(expert), "nodes": nodes, "action_type": "waypoint"},
        "cost_ratio_to_expert": ratio,
    }


def evaluation_kwargs(train_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env kwargs a zoo model is evaluated with: its training ones but the map source.

    A generalist trains on one set of random maps (``random_map``, e.g. another pool) and
    is evaluated on the env's own, which it never saw.
    """
    return {k: v for k, v in dict(train_kwargs or {}).items() if k != "random_map"}


def ci_thresholds(model: Any, env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The card's CI gate: thresholds with a margin over what the model measures today.

    The gate (``ri_gym.policy_bench.gates``, pytest marker ``rollout``) evaluates the model on
    ``CI_EPISODES`` episodes from ``EVAL_SEED`` and fails below ``min_*`` or above ``max_*``.
    """
    from ri_gym.evaluation import SB3Policy, evaluate

    ci = evaluate(env_id, SB3Policy(model), CI_EPISODES, EVAL_SEED, env_kwargs=env_kwargs)
    thresholds: dict[str, Any] = {
        "episodes": CI_EPISODES,
        "seed": EVAL_SEED,
        "min_success_rate": round(max(0.0, ci.success_rate - 0.1), 2),
    }
    if math.isfinite(ci.success_cost):
        thresholds["max_success_cost_mean"] = round(ci.success_cost * 1.05 + 0.05, 2)
    return {"thresholds": thresholds, "thresholds_measured": _summary(ci)}


def recard(zip_path: Path, run_dir: Path | None = None, episodes: int = 0) -> Path:
    """Refresh a card's commands (from its run folder, when given) and CI thresholds.

    With ``episodes > 0`` the evaluation against the expert is redone with today's code.
    """
    from rl_zoo3.utils import ALGOS

    card = load_card(zip_path)
    model = ALGOS[card["algo"]].load(str(zip_path), device="cpu")
    card.pop("ci", None)
    if run_dir is not None:
        record = json.loads((run_dir / "train_config.json").read_text())
        card["commands"] = _commands(record["config"], record["hyperparams"], run_dir)
    kwargs = dict(card.get("env_kwargs") or {})
    if episodes > 0:
        card["evaluation"] = evaluate_against_expert(model, card["env_id"], kwargs, episodes,
                                                     progress=False)
    card.update(ci_thresholds(model, card["env_id"], kwargs))
    atomic_write_text(zip_path.with_suffix(".yml"), yaml.safe_dump(card, sort_keys=False))
    return zip_path


def _commands(cfg: dict[str, Any], hp: dict[str, Any], run: Path) -> dict[str, str]:
    """The commands that retrain and export a zoo model, with a portable run folder."""
    from ri_gym.training.train import TrainConfig, command_for, rl_zoo3_command

    folder = f"runs/zoo/{env_name(cfg['env_id'])}-{cfg['algo']}"
    tc = TrainConfig(**{**cfg, "out": folder})
    hp_file = tc.hyperparams or f"training/hyperparams/{cfg['algo']}.yml"
    return {
        "ri_gym": command_for(tc),
        "rl_zoo3": f"{rl_zoo3_command(tc, hp_file)} -n {hp['n_timesteps']}",
        "export": f"python -m ri_gym.training.zoo export {folder}",
    }


def _bar(progress: bool, total: int, desc: str) -> Any:
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="episode")


def zoo_markdown(entries: list[dict[str, Any]]) -> str:
    """The zoo as a Markdown table: each model against the RI-RRT* expert on its seeds."""

    def num(x: Any, fmt: str) -> str:
        return "n/a" if x is None else format(x, fmt)

    lines = [
        "| env | algo | env kwargs | timesteps | train time | success (expert) "
        "| cost of successes (expert) | cost ratio |",
        "|---|---|---|---:|---:|---:|---:|---:|",
    ]
    for e in entries:
        ev, tr = e.get("evaluation", {}), e.get("trained", {})
        p, x = ev.get("policy", {}), ev.get("expert", {})
        kwargs = ", ".join(f"{k}={v}" for k, v in (e.get("env_kwargs") or {}).items()) or "-"
        seconds = tr.get("wall_seconds")
        lines.append(
            f"| `{e['env_id']}` | {e['algo']} | {kwargs} | {num(tr.get('timesteps'), ',')} "
            f"| {num(seconds / 60 if seconds else None, '.1f')} min "
            f"| {num(p.get('success_rate'), '.3f')} ({num(x.get('success_rate'), '.3f')}) "
            f"| {num(p.get('success_cost'), '.2f')} ({num(x.get('success_cost'), '.2f')}) "
            f"| {num(ev.get('cost_ratio_to_expert'), '.3f')} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m ri_gym.training.zoo export RUN_DIR [--episodes N]`` and ``list``."""
    parser = argparse.ArgumentParser(prog="python -m ri_gym.training.zoo", description=__doc__)
    sub = parser.add_subparsers(dest="action", required=True)
    exp = sub.add_parser("export", help="evaluate a run and copy it into the zoo")
    exp.add_argument("run_dir")
    exp.add_argument("--episodes", type=int, default=200)
    ls = sub.add_parser("list", help="list the zoo")
    ls.add_argument("--markdown", action="store_true", help="the README's zoo table")
    rc = sub.add_parser("recard", help="refresh a zoo card's commands and CI thresholds")
    rc.add_argument("zip_path")
    rc.add_argument("--run-dir", default=None)
    rc.add_argument("--episodes", type=int, default=0,
                    help="also redo the evaluation against the expert on this many episodes")
    args = parser.parse_args(argv)
    if args.action == "recard":
        run_dir = Path(args.run_dir) if args.run_dir else None
        print(recard(Path(args.zip_path), run_dir, args.episodes))
        return 0
    if args.action == "list" and args.markdown:
        print(zoo_markdown(zoo_entries()))
        return 0
    if args.action == "list":
        for e in zoo_entries():
            ev = e.get("evaluation", {}).get("policy", {})
            print(f"{e['env_id']:28s} {e['algo']:4s} success {ev.get('success_rate')} "
                  f"cost {ev.get('success_cost')}  {e['path']}")
        return 0
    print(export(args.run_dir, episodes=args.episodes))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
