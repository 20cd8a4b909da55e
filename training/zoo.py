"""The model zoo: trained agents in ``training/zoo/<EnvName>/<algo>.zip``, a YAML card beside each.

A card (``<algo>.yml``) holds the env id and keyword arguments the model was trained and
must be evaluated with, the resolved hyperparameters, the exact commands that retrain
it (ours and rl-zoo3's), its evaluation against the RI-RRT* expert on held-out seeds,
the thresholds the CI rollout tests hold it to, and the package versions.

Every zip loads with plain SB3 (``PPO.load(path)``); :func:`load_zoo_model` also returns
the card. ``python -m ri_gym.training.zoo export RUN_DIR`` selects a finished run's model
(:func:`select_model`: the final one unless the best evaluation or the model it started
from is better on 200 selection episodes), evaluates it against the expert and copies it
into the zoo with its card; the card's ``trained`` says the model's own timesteps and
whether it is a pure clone. ``python -m ri_gym.training.zoo verify CARD`` retrains a card's
``train_config`` and checks the result against the card's numbers (:func:`verify`).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import yaml

from ri_gym.envs.config import evaluation_kwargs
from ri_gym.fileio import atomic_write, atomic_write_text, yaml_text

__all__ = [
    "ZOO_DIR",
    "ZooError",
    "env_name",
    "export",
    "load_card",
    "load_zoo_model",
    "choose",
    "select_model",
    "verify",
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
    from ri_gym.training.train import rl_zoo3_algos

    path = zoo_path(env_id, algo, root)
    if not path.is_file():
        raise ZooError(f"no zoo model {algo} for {env_id} (looked for {path})")
    card = load_card(path)
    if card["env_id"] != env_id or card["algo"] != algo:
        raise ZooError(f"{path}: its card is for {card['algo']} on {card['env_id']}")
    try:
        model = rl_zoo3_algos()[algo].load(str(path), device="cpu")
    except Exception as exc:  # zipfile, pickle, torch errors: all mean a bad file
        raise ZooError(f"{path}: not a loadable {algo} model ({type(exc).__name__})") from None
    return model, card


def _summary(summary: Any, spc: float | None = None) -> dict[str, float | None]:
    def f(x: float | None) -> float | None:
        return None if x is None or not math.isfinite(x) else round(float(x), 4)

    out = {
        "success_rate": f(summary.success_rate),
        "arrival_rate": f(summary.arrival_rate),
        "collision_rate": f(summary.collision_rate),
        "timeout_rate": f(summary.timeout_rate),
        "success_cost": f(summary.success_cost),
        "success_bits": f(summary.success_bits),
        "mean_cost": f(summary.mean_cost),
    }
    if spc is not None:
        out["spc"] = f(spc)
    return out


def _mean_spc(summary: Any, env_id: str, env_kwargs: dict[str, Any]) -> float | None:
    """Mean SPC of a summary's episodes on a fixed built-in map.

    ``None`` on random maps, where ``c_ref`` would be a plan per episode (the benchmark
    reports those).
    """
    import gymnasium as gym

    from ri_gym.baselines.reference import REFERENCE_NODES, episode_spc, reference_cost

    if env_id not in REFERENCE_NODES:
        return None
    env = gym.make(env_id, **env_kwargs)
    try:
        env.reset(seed=EVAL_SEED)
        base = env.unwrapped
        c_ref = reference_cost(base.map, base.alpha, env_id)  # type: ignore[attr-defined]
    finally:
        env.close()
    spcs = [episode_spc({"arrival": r.arrival, "cost": r.cost}, c_ref) for r in summary.results]
    return math.fsum(spcs) / len(spcs)


#: The models of a run export considers, in order of preference on a tie.
CANDIDATES = ("model", "best_model", "start_model")
#: Episodes of the selection among them (reset seeds from the run's ``eval_seed``).
SELECTION_EPISODES = 200


def select_model(run_dir: str | Path, episodes: int = SELECTION_EPISODES,
                 progress: bool = False) -> tuple[Path, list[dict[str, Any]]]:
    """The run's model to publish: the final one, unless another is better on ``episodes``.

    The candidates (:data:`CANDIDATES`: the final model, the best training evaluation, the
    model training started from, i.e. the clone) are evaluated on the same ``episodes``
    episodes from the run's evaluation seed (which training never resets with, and which
    are not the card's reporting seeds) and ranked by
    :func:`ri_gym.training.callbacks.selection_key` on what the run selected on (its
    ``select``: success, then cost of successes; or SPC first); the final model wins ties.
    A run trained behind the chi^2 shield is evaluated behind it, a run with ``masks`` over
    the action masks (:func:`ri_gym.training.callbacks.deployed`).
    So a run never publishes a model below its start.

    Returns:
        The chosen zip and one row per candidate (``name``, ``timesteps``, ``success_rate``,
        ``arrival_rate``, ``success_cost``, ``spc`` on fixed maps, ``chosen``).
    """
    from ri_gym.evaluation import evaluate
    from ri_gym.training.callbacks import deployed, evaluate_with_spc
    from ri_gym.training.train import behind_shield, rl_zoo3_algos

    run = Path(run_dir)
    record = json.loads((run / "train_config.json").read_text())
    cfg, hp = record["config"], record["hyperparams"]
    kwargs = dict(hp.get("env_kwargs") or {})
    select = str(cfg.get("select", "success"))
    rows: list[dict[str, Any]] = []
    for name in CANDIDATES:
        path = run / f"{name}.zip"
        if not path.is_file():
            continue
        model = rl_zoo3_algos()[cfg["algo"]].load(str(path), device="cpu")
        policy = deployed(model, behind_shield(hp), bool(cfg.get("masks")))
        spc: float | None = None
        if select == "spc":  # c_ref per episode's map: random maps included
            summary, spc = evaluate_with_spc(cfg["env_id"], policy, episodes,
                                             int(cfg["eval_seed"]), kwargs)
        else:
            summary = evaluate(cfg["env_id"], policy, episodes, int(cfg["eval_seed"]),
                               env_kwargs=kwargs)
        rows.append({"name": name, "timesteps": int(model.num_timesteps),
                     **{k: v for k, v in _summary(summary, spc).items()
                        if k in ("success_rate", "arrival_rate", "success_cost", "spc")}})
        if progress:
            print(f"  {name}: success {summary.success_rate:.3f}, cost of successes "
                  f"{summary.success_cost:.3f} ({episodes} selection episodes)")
    if not rows:
        raise ZooError(f"{run}: no model.zip, best_model.zip or start_model.zip")
    chosen = choose(rows, select)
    return run / f"{chosen}.zip", rows


def choose(rows: list[dict[str, Any]], select: str = "success") -> str:
    """The candidate :func:`select_model` publishes; marks each row's ``chosen``.

    The first row (in :data:`CANDIDATES` order: the final model first) unless a later one
    ranks strictly higher by :func:`ri_gym.training.callbacks.selection_key`.

    >>> choose([{"name": "model", "success_rate": 0.9, "success_cost": 8.0},
    ...         {"name": "start_model", "success_rate": 0.9, "success_cost": 8.0}])
    'model'
    >>> choose([{"name": "model", "success_rate": 0.8, "success_cost": 7.0},
    ...         {"name": "start_model", "success_rate": 0.9, "success_cost": 9.0}])
    'start_model'
    >>> choose([{"name": "model", "success_rate": 0.98, "success_cost": 9.8, "spc": 0.86},
    ...         {"name": "best_model", "success_rate": 1.0, "success_cost": 10.7, "spc": 0.81}],
    ...        "spc")
    'model'
    """
    from ri_gym.training.callbacks import row_key

    best = rows[0]
    for row in rows[1:]:
        if row_key(row, select) > row_key(best, select):
            best = row
    for row in rows:
        row["chosen"] = row is best
    return str(best["name"])


def export(
    run_dir: str | Path,
    episodes: int = 200,
    expert_nodes: int | None = None,
    root: Path = ZOO_DIR,
    progress: bool = True,
    selection_episodes: int = SELECTION_EPISODES,
    note: str | None = None,
) -> Path:
    """Select a run's model (:func:`select_model`), evaluate it against the expert, copy it.

    Args:
        run_dir: A finished run folder of :func:`ri_gym.training.train.train`.
        episodes: Evaluation episodes (reset seeds ``EVAL_SEED ...``).
        expert_nodes: Planner vertices of the RI-RRT* expert (``None``: per env).
        root: The zoo folder.
        progress: Show progress bars.
        selection_episodes: Episodes of :func:`select_model`.
        note: A sentence for the card's ``note`` (required when the model chosen is a pure
            clone: say why RL did not improve it).

    Returns:
        The zoo zip written.

    Raises:
        ZooError: If the chosen model is a pure clone and no ``note`` says why.
    """
    run = Path(run_dir)
    record = json.loads((run / "train_config.json").read_text())
    cfg, hp = record["config"], record["hyperparams"]
    env_id, algo = cfg["env_id"], cfg["algo"]
    model_path, selection = select_model(run, selection_episodes, progress)
    from ri_gym.training.train import behind_shield, rl_zoo3_algos

    model = rl_zoo3_algos()[algo].load(str(model_path), device="cpu")
    env_kwargs = evaluation_kwargs(hp.get("env_kwargs"))
    shield, masks = behind_shield(hp), bool(cfg.get("masks"))
    evaluation = evaluate_against_expert(model, env_id, env_kwargs, episodes, expert_nodes,
                                         progress, f"zoo {algo} {env_id}", shield=shield,
                                         masks=masks)
    summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() \
        else {}
    own = model_path.with_suffix(".yml")
    trained = dict(yaml.safe_load(own.read_text())["trained"]) if own.is_file() else {}
    trained["timesteps"] = int(model.num_timesteps)
    trained.setdefault("pure_clone", False)
    if trained["pure_clone"] and not note:
        raise ZooError(f"{run}: the model chosen is the pure clone ({model_path.name}); "
                       "export it with --note saying why RL did not improve it")
    trained.update({"wall_seconds": summary.get("wall_seconds"), "model": model_path.name,
                    "selection": {"episodes": selection_episodes, "seed": cfg["eval_seed"],
                                  "candidates": selection}})
    card = {
        "env_id": env_id,
        "algo": algo,
        "env_kwargs": env_kwargs,
        **({"shield": True} if shield else {}),
        **({"masks": True} if masks else {}),
        "trained": trained,
        **({"note": note} if note else {}),
        "commands": _commands(cfg, hp, run),
        "train_config": {k: v for k, v in cfg.items() if k not in ("out", "progress")},
        "evaluation": evaluation,
        **ci_thresholds(model, env_id, env_kwargs, shield=shield, masks=masks),
        "hyperparams": {env_id: hp},
        "versions": record.get("versions", {}),
        "exported": time.strftime("%Y-%m-%d", time.gmtime()),
    }
    target = zoo_path(env_id, algo, root)

    atomic_write(target, lambda tmp: compressed_copy(model_path, tmp))
    atomic_write_text(target.with_suffix(".yml"), yaml_text(card))
    return target


def compressed_copy(src: str | Path, dst: str | Path) -> None:
    """Copy an SB3 zip for the zoo: members deflated, the optimizer without its moments.

    SB3 stores the members uncompressed; deflated, the weights of a 256x256 network shrink
    by about 8 %. ``policy.optimizer.pth`` keeps its parameter groups (learning rate,
    betas, ...) but not Adam's per-parameter moments, which are twice the network's size
    and matter only to a run that goes on training: a zoo model is for evaluating and for
    starting new runs (which resume from their own run folder's checkpoints, moments and
    all). ``PPO.load`` reads the copy as the original, with the same weights and actions;
    the copy of the 68-input generalist is 0.7 MB instead of 2.1 MB, under git's 2 MB.
    """
    import io
    import zipfile

    import torch

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "policy.optimizer.pth":
                state = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
                state["state"] = {}
                buffer = io.BytesIO()
                torch.save(state, buffer)
                data = buffer.getvalue()
            zout.writestr(info.filename, data)


def evaluate_against_expert(
    model: Any,
    env_id: str,
    env_kwargs: dict[str, Any],
    episodes: int = 200,
    expert_nodes: int | None = None,
    progress: bool = True,
    desc: str = "zoo",
    shield: bool = False,
    masks: bool = False,
) -> dict[str, Any]:
    """A card's ``evaluation``: the model and the waypoint RI-RRT* expert on the same seeds.

    The expert runs with the model's env kwargs (its goal: ``goal_confidence`` included)
    but its own action type; the model behind the chi^2 shield with ``shield``, over the
    action masks with ``masks`` (:func:`ri_gym.training.callbacks.deployed`).
    """
    from ri_gym.baselines.expert import RIRRTExpert
    from ri_gym.baselines.expert import expert_nodes as nodes_for
    from ri_gym.evaluation import evaluate
    from ri_gym.training.callbacks import deployed

    bar = _bar(progress, 2 * episodes, desc)
    tick = (lambda k, r: bar.update(1)) if bar is not None else None
    learned = evaluate(env_id, deployed(model, shield, masks), episodes, EVAL_SEED,
                       env_kwargs=env_kwargs, callback=tick)
    nodes = expert_nodes or nodes_for(env_id)
    expert_kwargs = {k: v for k, v in env_kwargs.items() if k not in ("n_headings", "action_type")}
    expert_kwargs["action_type"] = "waypoint"
    expert = evaluate(env_id, RIRRTExpert(nodes=nodes), episodes, EVAL_SEED,
                      env_kwargs=expert_kwargs, callback=tick)
    if bar is not None:
        bar.close()
    ratio = None
    if math.isfinite(learned.success_cost) and math.isfinite(expert.success_cost):
        ratio = round(learned.success_cost / expert.success_cost, 4)
    return {
        "seeds": [EVAL_SEED, EVAL_SEED + episodes - 1],
        "episodes": episodes,
        "noise": True,
        "policy": _summary(learned, _mean_spc(learned, env_id, env_kwargs)),
        "expert": {**_summary(expert, _mean_spc(expert, env_id, expert_kwargs)),
                   "nodes": nodes, "action_type": "waypoint"},
        "cost_ratio_to_expert": ratio,
    }


def ci_thresholds(model: Any, env_id: str, env_kwargs: dict[str, Any],
                  shield: bool = False, masks: bool = False) -> dict[str, Any]:
    """The card's CI gate: thresholds with a margin over what the model measures today.

    The gate (``ri_gym.policy_bench.gates``, pytest marker ``rollout``) evaluates the model on
    ``CI_EPISODES`` episodes from ``EVAL_SEED`` and fails below ``min_*`` or above ``max_*``;
    behind the chi^2 shield with ``shield`` and over the masks with ``masks``, as the
    gate's policy spec runs such a card.
    """
    from ri_gym.evaluation import evaluate
    from ri_gym.training.callbacks import deployed

    ci = evaluate(env_id, deployed(model, shield, masks), CI_EPISODES, EVAL_SEED,
                  env_kwargs=env_kwargs)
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
    from ri_gym.training.train import rl_zoo3_algos

    card = load_card(zip_path)
    model = rl_zoo3_algos()[card["algo"]].load(str(zip_path), device="cpu")
    card.pop("ci", None)
    if run_dir is not None:
        record = json.loads((run_dir / "train_config.json").read_text())
        card["commands"] = _commands(record["config"], record["hyperparams"], run_dir)
    kwargs = dict(card.get("env_kwargs") or {})
    shield, masks = bool(card.get("shield")), bool(card.get("masks"))
    if episodes > 0:
        card["evaluation"] = evaluate_against_expert(model, card["env_id"], kwargs, episodes,
                                                     progress=False, shield=shield, masks=masks)
    card.update(ci_thresholds(model, card["env_id"], kwargs, shield=shield, masks=masks))
    atomic_write_text(zip_path.with_suffix(".yml"), yaml_text(card))
    return zip_path


#: ``verify``'s tolerances: success within this many points, cost within this fraction.
VERIFY_SUCCESS_POINTS = 0.03
VERIFY_COST_FRACTION = 0.03


def verify(card_path: str | Path, out: str | Path | None = None,
           progress: bool = True) -> dict[str, Any]:
    """Retrain a zoo model from its card and check the result against the card's numbers.

    The card's ``train_config`` is trained again (into ``out``, or a temporary folder that
    is removed), the model is selected as :func:`export` selects it, and evaluated on the
    card's seeds. It passes when its success rate is within :data:`VERIFY_SUCCESS_POINTS`
    of the card's and its cost of successes within :data:`VERIFY_COST_FRACTION`.

    Returns:
        ``{"ok": bool, "card": {...}, "retrained": {...}, "seconds": float, "run_dir": str}``.

    Raises:
        ZooError: If the card is missing, corrupt, or has no ``train_config``.
    """
    import tempfile

    from ri_gym.evaluation import evaluate
    from ri_gym.training.callbacks import deployed
    from ri_gym.training.train import train

    path = Path(card_path)
    zip_path = path.with_suffix(".zip")
    card = load_card(zip_path)
    config = card.get("train_config")
    if not isinstance(config, dict) or "env_id" not in config:
        raise ZooError(f"{zip_path.with_suffix('.yml')}: no train_config to retrain from "
                       "(export the run again)")
    clock = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ri_gym_verify_") as tmp:
        run = Path(out) if out is not None else Path(tmp) / "run"
        options = {k: v for k, v in config.items() if k not in ("env_id", "algo")}
        train(config["env_id"], config["algo"], out=str(run), progress=progress, **options)
        chosen, _ = select_model(run)
        from ri_gym.training.train import rl_zoo3_algos

        model = rl_zoo3_algos()[config["algo"]].load(str(chosen), device="cpu")
        ev = card["evaluation"]
        summary = evaluate(card["env_id"],
                           deployed(model, bool(card.get("shield")), bool(card.get("masks"))),
                           int(ev["episodes"]),
                           int(ev["seeds"][0]), env_kwargs=dict(card.get("env_kwargs") or {}))
    want = ev["policy"]
    got = _summary(summary)
    success_ok = abs(float(got["success_rate"] or 0.0) - float(want["success_rate"])) \
        <= VERIFY_SUCCESS_POINTS + 1e-9
    if want.get("success_cost") is None or got["success_cost"] is None:
        cost_ok = want.get("success_cost") is None and got["success_cost"] is None
    else:
        cost_ok = abs(got["success_cost"] / float(want["success_cost"]) - 1.0) \
            <= VERIFY_COST_FRACTION + 1e-9
    return {"ok": bool(success_ok and cost_ok), "card": want, "retrained": got,
            "model": chosen.name, "seconds": round(time.perf_counter() - clock, 1),
            "run_dir": str(run) if out is not None else None}


def _commands(cfg: dict[str, Any], hp: dict[str, Any], run: Path) -> dict[str, str]:
    """The commands that retrain and export a zoo model, with a portable run folder.

    rl-zoo3's command names our hyperparameter file when the run used its entry as it is,
    else the resolved ``hyperparams.yml`` the ``ri_gym`` command writes in the run folder
    (the card's ``hyperparams`` holds the same, keyed by env id).
    """
    from ri_gym.training.train import TrainConfig, command_for, rl_zoo3_command, validate

    folder = f"runs/zoo/{env_name(cfg['env_id'])}-{cfg['algo']}"
    tc = TrainConfig(**{**cfg, "out": folder})
    name = tc.hyperparams or cfg["algo"]
    ours = not name.endswith((".yml", ".yaml"))  # one of ours by name, e.g. ppo_scratch
    hp_file = f"training/hyperparams/{name}.yml" if ours else name
    plain = TrainConfig(env_id=tc.env_id, algo=tc.algo, hyperparams=tc.hyperparams)
    if validate(plain) != hp:
        # the options changed the file's entry (--shaping, --timesteps, ...): rl-zoo3 reads
        # the resolved file that the ri_gym command writes (the card's hyperparams too)
        hp_file = f"{folder}/hyperparams.yml"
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
        "| env | algo | how | own timesteps | success (expert) | arrival (expert) "
        "| SPC (expert) | cost of successes (expert) | cost ratio |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for e in entries:
        ev, tr = e.get("evaluation", {}), e.get("trained", {})
        p, x = ev.get("policy", {}), ev.get("expert", {})
        hyper = (e.get("train_config") or {}).get("hyperparams") or e["algo"]
        how = "pure clone" if tr.get("pure_clone") else (
            "clone, then RL" if tr.get("demonstrations") else "RL from scratch")
        shaping = (tr.get("shaping") or {}).get("potential")
        lines.append(
            f"| `{e['env_id']}` | {e['algo']} | {how} (`{hyper}`"
            f"{f', {shaping} shaping' if shaping else ''}) "
            f"| {num(tr.get('timesteps'), ',')} "
            f"| {num(p.get('success_rate'), '.3f')} ({num(x.get('success_rate'), '.3f')}) "
            f"| {num(p.get('arrival_rate'), '.3f')} ({num(x.get('arrival_rate'), '.3f')}) "
            f"| {num(p.get('spc'), '.3f')} ({num(x.get('spc'), '.3f')}) "
            f"| {num(p.get('success_cost'), '.2f')} ({num(x.get('success_cost'), '.2f')}) "
            f"| {num(ev.get('cost_ratio_to_expert'), '.3f')} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m ri_gym.training.zoo export RUN_DIR``, ``verify CARD``, ``list``, ``recard``."""
    parser = argparse.ArgumentParser(prog="python -m ri_gym.training.zoo", description=__doc__)
    sub = parser.add_subparsers(dest="action", required=True)
    exp = sub.add_parser("export", help="evaluate a run and copy it into the zoo")
    exp.add_argument("run_dir")
    exp.add_argument("--episodes", type=int, default=200)
    exp.add_argument("--note", default=None,
                     help="a sentence for the card (required for a pure clone: why)")
    ls = sub.add_parser("list", help="list the zoo")
    ls.add_argument("--markdown", action="store_true", help="the README's zoo table")
    rc = sub.add_parser("recard", help="refresh a zoo card's commands and CI thresholds")
    rc.add_argument("zip_path")
    rc.add_argument("--run-dir", default=None)
    rc.add_argument("--episodes", type=int, default=0,
                    help="also redo the evaluation against the expert on this many episodes")
    vf = sub.add_parser("verify", help="retrain a zoo model from its card and check its numbers")
    vf.add_argument("card", help="a zoo card (<algo>.yml) or its zip")
    vf.add_argument("--out", default=None, help="keep the retrained run here")
    args = parser.parse_args(argv)
    if args.action == "verify":
        try:
            result = verify(args.card, args.out)
        except ZooError as exc:
            print(f"error: {exc}")
            return 2
        want, got = result["card"], result["retrained"]
        print(f"card:      success {want['success_rate']:.3f}, cost of successes "
              f"{want['success_cost']}")
        print(f"retrained: success {got['success_rate']:.3f}, cost of successes "
              f"{got['success_cost']} ({result['model']}, {result['seconds']:.0f} s)")
        print("verified" if result["ok"] else
              f"NOT verified (tolerance: success {VERIFY_SUCCESS_POINTS:.2f}, "
              f"cost {VERIFY_COST_FRACTION:.0%})")
        return 0 if result["ok"] else 1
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
    try:
        print(export(args.run_dir, episodes=args.episodes, note=args.note))
    except ZooError as exc:
        print(f"error: {exc}")
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
