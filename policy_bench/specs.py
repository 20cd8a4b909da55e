"""Policy specs: the text that names a policy on the command line, and what it runs with.

A spec is one of

* ``rrt`` (or ``rrt:N``): the open-loop RI-RRT* expert
  (:class:`ri_gym.baselines.expert.RIRRTExpert`),
  planned once per map with ``N`` nodes (default per env: :data:`RRT_NODES`);
* ``rrt-replan`` (or ``rrt-replan:N``): RI-RRT* re-planned from the current belief after
  every measurement (:class:`ri_gym.baselines.replan.ReplanningExpert`, re-plans of ``N`` nodes,
  default :data:`REPLAN_NODES`);
* ``never``, ``always``, ``periodic:K``, ``threshold:M``: the route-following sensing
  heuristics of :mod:`ri_gym.baselines.heuristics` (``SenseEveryK(K)``,
  ``ClearanceTriggered(margin=M)``);
* a path to a Stable-Baselines3 model zip: the algorithm is read from ``<name>.yml``
  beside it (key ``algo``), else from the zip's own ``data``; optional yml keys
  ``env_kwargs`` (keyword arguments its env needs), ``name``, ``vecnormalize`` (a
  pickled ``VecNormalize`` beside the zip whose observation statistics to apply) and
  ``thresholds`` (its CI gate, see :mod:`ri_gym.policy_bench.gates`). With the suffix
  ``@sample`` (``MODEL.zip@sample``, labelled ``<name>@sample``) its actions are drawn from
  the policy's distribution, seeded per episode, instead of taken at its mode
  (:class:`ri_gym.evaluation.SB3Policy` with ``deterministic=False``); with ``@mask``
  (``MODEL.zip@mask``, either order with ``@sample``) only over the actions the env's
  action masks allow (``SB3Policy(masks=True)``: no action that changes nothing; a
  ``MaskablePPO`` model gets them without it);
* ``module:Class``: a user's own policy class, built with no arguments; it must have
  ``reset(view)`` and ``__call__(obs, info)`` (:class:`ri_gym.evaluation.Policy`) and may
  set a class attribute ``env_kwargs`` (e.g. ``{"action_type": "continuous"}``).

Every policy of one benchmark runs on the same env id, map, alpha and reset seeds; a spec
only adds the env keyword arguments its action interface needs
(:attr:`PolicySpec.env_kwargs`: ``action_type="waypoint"`` for RI-RRT*, the default
discrete actions for the heuristics). Specs are plain, picklable values: the policy is
built where it runs (:meth:`PolicySpec.make`), e.g. in a Ray worker.

>>> parse_spec("periodic:5").name, parse_spec("rrt").env_kwargs
('periodic:5', {'action_type': 'waypoint'})
>>> parse_spec("nonsense")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ri_gym.policy_bench.specs.SpecError: unknown policy spec 'nonsense' (expected rrt, rrt-replan, ...
"""

from __future__ import annotations

import importlib
import json
import math
import pickle
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ri_gym.baselines.expert import DEFAULT_NODES, EXPERT_NODES
from ri_gym.envs import ENV_SPECS
from ri_gym.envs.config import evaluation_kwargs
from ri_gym.evaluation.policy import AgentView

__all__ = [
    "REPLAN_NODES",
    "RRT_NODES",
    "MASK_SUFFIX",
    "MODEL_SUFFIXES",
    "SAMPLE_SUFFIX",
    "ModelPolicy",
    "NoPlanFallback",
    "PolicySpec",
    "SPEC_KINDS",
    "SpecError",
    "SpecKind",
    "check_env_fit",
    "load_model",
    "model_metadata",
    "parse_spec",
    "register_spec_kind",
    "resolve_env_id",
    "role_of",
    "split_model_suffixes",
    "zoo_specs",
]

#: Tree vertices of the open-loop expert per env id (the expert's own table).
RRT_NODES: dict[str, int] = EXPERT_NODES
#: Tree vertices of each re-plan of ``rrt-replan`` per env id (a modest budget).
REPLAN_NODES: dict[str, int] = {
    "ri_gym/Corridor1D-v0": 300,
    "ri_gym/DiagonalWall-v0": 1000,
    "ri_gym/MultiObstacle-v0": 800,
    "ri_gym/RandomObstacles-v0": 800,
}
DEFAULT_RRT_NODES = DEFAULT_NODES
DEFAULT_REPLAN_NODES = 800


#: Known algorithms: name -> (module, class).
ALGOS: dict[str, tuple[str, str]] = {
    "ppo": ("stable_baselines3", "PPO"),
    "a2c": ("stable_baselines3", "A2C"),
    "dqn": ("stable_baselines3", "DQN"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "ddpg": ("stable_baselines3", "DDPG"),
    "qrdqn": ("sb3_contrib", "QRDQN"),
    "tqc": ("sb3_contrib", "TQC"),
    "trpo": ("sb3_contrib", "TRPO"),
    "maskableppo": ("sb3_contrib", "MaskablePPO"),
    "ppomask": ("sb3_contrib", "MaskablePPO"),  # rl-zoo3's name, ppo_mask
    "ars": ("sb3_contrib", "ARS"),
    "crossq": ("sb3_contrib", "CrossQ"),
}
#: Policy-class module of a saved model -> its algorithm (shared modules: see below).
_POLICY_MODULES = {
    "stable_baselines3.dqn.policies": "dqn",
    "stable_baselines3.sac.policies": "sac",
    "stable_baselines3.td3.policies": "td3",
    "sb3_contrib.qrdqn.policies": "qrdqn",
    "sb3_contrib.tqc.policies": "tqc",
    "sb3_contrib.ppo_mask.policies": "maskableppo",
    "sb3_contrib.common.maskable.policies": "maskableppo",
    "sb3_contrib.ars.policies": "ars",
    "sb3_contrib.crossq.policies": "crossq",
}
#: Replaced on load: schedules pickled by another Python may not unpickle, and
#: evaluation never uses them.
_CUSTOM_OBJECTS: dict[str, Any] = {
    "learning_rate": 0.0,
    "lr_schedule": lambda _: 0.0,
    "clip_range": lambda _: 0.0,
    "clip_range_vf": None,
    "exploration_schedule": lambda _: 0.0,
}


#: Models trained on these ids have seen a new map every episode: they may run on any id.
GENERALIST_IDS = ("ri_gym/RandomObstacles-v0", "ri_gym/RandomTasks-v0")


class SpecError(ValueError):
    """A bad policy spec, env id or model file (one line naming the problem)."""


# ----------------------------------------------------------------------- env ids
def resolve_env_id(text: str) -> str:
    """The registered ri_gym id that ``text`` names (:func:`ri_gym.envs.resolve_env_id`).

    >>> resolve_env_id("MultiObstacle")
    'ri_gym/MultiObstacle-v0'

    Raises:
        SpecError: If it names no ri_gym env.
    """
    from ri_gym.envs import resolve_env_id as resolve

    try:
        return resolve(text)
    except ValueError as exc:
        raise SpecError(str(exc)) from None


def env_name(env_id: str) -> str:
    """``ri_gym/MultiObstacle-v0`` -> ``MultiObstacle`` (the zoo's folder name)."""
    name = env_id.split("/")[-1]
    return name[: -len("-v0")] if name.endswith("-v0") else name


# ---------------------------------------------------------------------- models
def _read_yaml(path: Path) -> dict[str, Any]:
    """A card, or rl-zoo3's ``config.yml``/``args.yml`` (``OrderedDict`` dumps), as a dict.

    Safe loading: the one Python tag rl-zoo3 writes, ``OrderedDict``, becomes a dict; no
    other object is built.
    """
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def ordered(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
        args = loader.construct_sequence(node, deep=True)  # type: ignore[arg-type]
        return dict(args[0]) if args else {}

    Loader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
                           ordered)
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=Loader)  # noqa: S506
    except (OSError, yaml.YAMLError) as exc:
        raise SpecError(
            f"{path}: not a readable YAML file ({' '.join(str(exc).split())})"
        ) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise SpecError(f"{path}: expected a mapping of keys, got {type(data).__name__}")
    return data


def _rl_zoo3_metadata(zip_path: Path) -> dict[str, Any]:
    """A card made from rl-zoo3's run folder: ``<run>/<env name>/{config,args,env_kwargs}.yml``."""
    folder = zip_path.parent
    candidates = [folder / zip_path.stem]
    if folder.is_dir():
        candidates += sorted(d for d in folder.iterdir() if d.is_dir())
    params = next((d for d in candidates if (d / "config.yml").is_file()), None)
    if params is None:
        return {}
    config = _read_yaml(params / "config.yml")
    args = _read_yaml(params / "args.yml") if (params / "args.yml").is_file() else {}
    meta: dict[str, Any] = {"card": str(params / "config.yml")}
    env = args.get("env") or args.get("env_id")  # rl-zoo3's own args, or ri-gym train's
    if env:
        meta["env_id"] = str(env)
    if args.get("algo"):
        meta["algo"] = str(args["algo"])
    env_kwargs = {**dict(config.get("env_kwargs") or {}), **dict(args.get("env_kwargs") or {})}
    if (params / "env_kwargs.yml").is_file():  # rl-zoo3's models from the Hugging Face hub
        env_kwargs.update(_read_yaml(params / "env_kwargs.yml"))
    if env_kwargs:
        meta["env_kwargs"] = env_kwargs
    if config.get("normalize") and (params / "vecnormalize.pkl").is_file():
        meta["vecnormalize"] = str((params / "vecnormalize.pkl").relative_to(folder))
    return meta


def model_metadata(path: str | Path) -> dict[str, Any]:
    """The card of a model zip as a dict (empty if there is none).

    Our card is ``<name>.yml`` beside the zip (``ri-gym train`` and the zoo write it); else
    rl-zoo3's own ``config.yml``/``args.yml`` of the run the zip is in are read.
    """
    p = Path(path)
    for yml in (p.with_suffix(".yml"), p.with_suffix(".yaml")):
        if yml.exists():
            return {"card": str(yml), **_read_yaml(yml)}
    return _rl_zoo3_metadata(p)


def _algo_from_zip(path: Path) -> str | None:
    """The algorithm a SB3 zip was saved by, read from its ``data`` JSON (None: unsure)."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except zipfile.BadZipFile:
        raise SpecError(f"model file {str(path)!r} is corrupt (not a zip archive)") from None
    except KeyError:
        raise SpecError(
            f"model file {str(path)!r} is not a Stable-Baselines3 model (no 'data' entry)"
        ) from None
    except (ValueError, OSError) as exc:
        raise SpecError(f"model file {str(path)!r} is corrupt ({exc})") from None
    if not isinstance(data, dict):
        raise SpecError(f"model file {str(path)!r} is corrupt (its 'data' is no mapping)")
    policy_class = data.get("policy_class")
    module = policy_class.get("__module__", "") if isinstance(policy_class, dict) else ""
    if module in _POLICY_MODULES:
        return _POLICY_MODULES[module]
    if "recurrent" in module:
        raise SpecError(
            f"model file {str(path)!r} holds a recurrent policy; the benchmark evaluates "
            "feed-forward policies only"
        )
    if module.endswith("common.policies"):
        if "clip_range" in data:
            return "ppo"
        if "cg_max_steps" in data:
            return "trpo"
        return "a2c"
    return None


def _algo_class(algo: str) -> Any:
    key = algo.lower().replace("_", "").replace("-", "")
    if key not in ALGOS:
        raise SpecError(f"unknown algorithm {algo!r} (known: {', '.join(ALGOS)})")
    module, name = ALGOS[key]
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        raise SpecError(f"algorithm {algo!r} needs the package {module!r}") from None


def load_model(path: str | Path) -> tuple[Any, str]:
    """Load a SB3 model zip on the CPU; return it and its algorithm's name.

    The algorithm comes from ``<name>.yml`` beside the zip (key ``algo``), else from the
    zip's ``data``; failing both, every known algorithm's ``load`` is tried.

    Raises:
        SpecError: If the file is missing, corrupt or not loadable as the algorithm.
    """
    p = Path(path)
    if not p.is_file():
        raise SpecError(f"model file {str(p)!r} not found")
    meta = model_metadata(p)
    detected = _algo_from_zip(p)
    algo = meta.get("algo")
    source = f"{p.with_suffix('.yml').name}" if algo else "the zip"
    candidates = [str(algo)] if algo else ([detected] if detected else list(ALGOS))
    errors = []
    for name in candidates:
        cls = _algo_class(name) if algo or detected else _try_algo_class(name)
        if cls is None:
            continue
        try:
            model = cls.load(str(p), device="cpu", custom_objects=_CUSTOM_OBJECTS)
        except Exception as exc:  # SB3 raises many kinds; report one line
            errors.append(f"{name}: {type(exc).__name__}: {' '.join(str(exc).split())}")
            continue
        return model, name.lower()
    if algo or detected:
        raise SpecError(
            f"could not load model {str(p)!r} as {candidates[0]} (from {source}): "
            f"{errors[0] if errors else 'unknown error'}"
        )
    raise SpecError(f"could not load model {str(p)!r} with any known algorithm")


def _try_algo_class(name: str) -> Any:
    try:
        return _algo_class(name)
    except SpecError:
        return None


class ModelPolicy:
    """A SB3 model as a :class:`ri_gym.evaluation.Policy` (loaded lazily, where it runs).

    Args:
        path: The model zip.
        vecnormalize: A pickled ``VecNormalize`` whose observation statistics normalise
            the observations the model sees (``None``: raw observations).
        deterministic: Use the deterministic action.
        masks: Act over the env's action masks (:class:`ri_gym.evaluation.SB3Policy`;
            ``None``: when the model takes them).
    """

    def __init__(self, path: str, vecnormalize: str | None = None,
                 deterministic: bool = True, masks: bool | None = None) -> None:
        from ri_gym.evaluation.policy import SB3Policy

        model, self.algo = load_model(path)
        self.name = Path(path).stem
        try:
            self._policy = SB3Policy(model, deterministic=deterministic, masks=masks)
        except ValueError as exc:
            raise SpecError(f"model {path!r}: {exc}") from None
        self.model = model
        self._normalizer = None
        if vecnormalize is not None:
            try:
                with open(vecnormalize, "rb") as fh:
                    self._normalizer = pickle.load(fh)
            except (OSError, pickle.UnpicklingError, EOFError) as exc:
                raise SpecError(
                    f"cannot read VecNormalize file {vecnormalize!r}: {exc}"
                ) from None

    def reset(self, view: AgentView) -> None:
        """Check nothing; remember the action type (see :class:`SB3Policy`)."""
        self._policy.reset(view)

    def _normalised(self, obs: Any) -> Any:
        if self._normalizer is not None and getattr(self._normalizer, "norm_obs", False):
            return self._normalizer.normalize_obs(np.asarray(obs))
        return obs

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The model's action for the (normalised) observation."""
        return self._policy(self._normalised(obs), info)

    def action_probabilities(self, obs: Any, masks: np.ndarray | None = None) -> np.ndarray:
        """The model's action probabilities on the normalised observation.

        :meth:`ri_gym.evaluation.SB3Policy.action_probabilities`; the chi^2 shield reads it.

        Raises:
            ValueError: For a model with no categorical actor (DQN, ``Box`` actions).
        """
        return self._policy.action_probabilities(self._normalised(obs), masks)


# ------------------------------------------------------------ planner fallback
class NoPlanFallback:
    """Wraps a planning expert: when no plan is found, stay put (the episode times out).

    A planner failure thus counts as a failed episode on the same seed as every other
    policy's, instead of an exception. :attr:`no_plan` says whether the episode had none.
    """

    def __init__(self, expert: Any) -> None:
        self.expert = expert
        self.name = getattr(expert, "name", type(expert).__name__)
        self.no_plan = False
        self._view: AgentView | None = None

    def reset(self, view: AgentView) -> None:
        """Plan; on :class:`ri_gym.baselines.rrt.NoPlanFound` fall back to staying."""
        from ri_gym.baselines.rrt import NoPlanFound

        self._view = view
        try:
            self.expert.reset(view)
            self.no_plan = False
        except NoPlanFound:
            self.no_plan = True

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The expert's action, or a waypoint onto the current mean without sensing."""
        if not self.no_plan:
            return self.expert(obs, info)
        assert self._view is not None
        return self._view.waypoint_action(np.asarray(info["belief_mean"]), None)


# ----------------------------------------------------------------------- specs
@dataclass(frozen=True)
class PolicySpec:
    """A parsed policy spec: what to build and the env keyword arguments it needs.

    Attributes:
        text: The spec as written (``rrt``, ``periodic:5``, a path, ``module:Class``).
        name: Its label in tables and figures.
        kind: The name of its :class:`SpecKind` in :data:`SPEC_KINDS` (``"rrt"``,
            ``"rrt-replan"``, ``"heuristic"``, ``"model"``, ``"class"`` or a registered one).
        env_kwargs: Keyword arguments of ``gymnasium.make`` the policy's actions need
            (``action_type``); the map, alpha and seeds are the benchmark's.
        params: Kind-specific parameters (node budget, ``K``, ``M``, path, class).
    """

    text: str
    name: str
    kind: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def spec_kind(self) -> SpecKind:
        """Its entry of :data:`SPEC_KINDS`.

        Raises:
            SpecError: If no kind of that name is registered (in this process).
        """
        try:
            return SPEC_KINDS[self.kind]
        except KeyError:
            raise SpecError(f"policy spec {self.text!r}: no spec kind {self.kind!r} is "
                            "registered in this process (register_spec_kind)") from None

    @property
    def learned(self) -> bool:
        """A learned (or user-supplied) policy rather than a planner or heuristic."""
        return self.spec_kind.role == "learned"

    def resolved_params(self, env_id: str) -> dict[str, Any]:
        """``params`` with the kind's per-env defaults filled in (e.g. node budgets)."""
        kind = self.spec_kind
        return {**self.params, **(kind.defaults(self, env_id) if kind.defaults else {})}

    def describe(self, env_id: str) -> dict[str, Any]:
        """A JSON-ready description (resolved parameters included)."""
        return {"spec": self.text, "name": self.name, "kind": self.kind,
                "env_kwargs": dict(self.env_kwargs), "params": self.resolved_params(env_id)}

    def make(self, env_id: str) -> Any:
        """Build the policy for episodes of ``env_id``.

        Raises:
            SpecError: If a model or class cannot be loaded or built.
        """
        return self.spec_kind.build(self, env_id)


@dataclass(frozen=True)
class SpecKind:
    """One kind of policy spec: how to parse it, what it needs from the env, how to build it.

    Attributes:
        name: The kind's name (:attr:`PolicySpec.kind`).
        parse: ``parse(text) -> PolicySpec | None``: the spec if ``text`` is of this kind
            (``None``: not this kind; raise :class:`SpecError` for a bad one of this kind).
            It sets the spec's ``env_kwargs``: the env settings its actions need.
        build: ``build(spec, env_id) -> policy`` (a :class:`ri_gym.evaluation.Policy`).
        role: ``"planner"``, ``"heuristic"`` or ``"learned"``: how reports group it (a
            learned policy is one behaviour at one alpha, a planner re-plans per alpha).
        defaults: Optional ``defaults(spec, env_id) -> dict``: per-env parameters filled
            in for reports (e.g. node budgets).
        check: Optional ``check(spec, env_id, env, policy)``: raise :class:`SpecError` if the
            built policy does not fit the env (e.g. a model's spaces).
        form: How the spec is written, for the error message of an unknown spec.
        fallback: Tried after every other kind (the built-in model paths and
            ``module:Class``, which would claim most texts with a colon).
    """

    name: str
    parse: Callable[[str], PolicySpec | None]
    build: Callable[[PolicySpec, str], Any]
    role: str = "learned"
    defaults: Callable[[PolicySpec, str], dict[str, Any]] | None = None
    check: Callable[[PolicySpec, str, gym.Env, Any], None] | None = None
    form: str = ""
    fallback: bool = False

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise ValueError(f"role must be one of {', '.join(ROLES)}, got {self.role!r}")


#: What a kind is to the reports.
ROLES = ("planner", "heuristic", "learned")
#: The registered spec kinds, tried in order by :func:`parse_spec` (fallbacks last).
SPEC_KINDS: dict[str, SpecKind] = {}


def register_spec_kind(kind: SpecKind, *, replace: bool = False) -> SpecKind:
    """Add a kind of policy spec, tried before the fallbacks (model paths, ``module:Class``).

    A policy spec names its kind by name, so a process that builds the policy (a Ray
    worker, say) must have registered it too: register at import time of a module the
    workers import.

    >>> k = register_spec_kind(SpecKind("demo-kind",
    ...     parse=lambda t: PolicySpec(t, t, "demo-kind") if t == "demo" else None,
    ...     build=lambda spec, env_id: _build_class("ri_gym.baselines.heuristics",
    ...                                             "NeverSense", spec.text)))
    >>> parse_spec("demo").kind, type(parse_spec("demo").make("ri_gym/Corridor1D-v0")).__name__
    ('demo-kind', 'NeverSense')
    >>> _ = SPEC_KINDS.pop("demo-kind")

    Raises:
        ValueError: If a kind of that name exists and ``replace`` is false.
    """
    if kind.name in SPEC_KINDS and not replace:
        raise ValueError(f"a spec kind {kind.name!r} is registered already")
    SPEC_KINDS[kind.name] = kind
    return kind


def role_of(kind: str) -> str:
    """The role of a kind name as results files record it (unknown kinds: ``"learned"``)."""
    entry = SPEC_KINDS.get(kind)
    return entry.role if entry is not None else "learned"


def _planner_defaults(spec: PolicySpec, env_id: str) -> dict[str, Any]:
    """The node budgets an ``rrt``/``rrt-replan`` spec uses on ``env_id``."""
    nodes = spec.params.get("nodes") or RRT_NODES.get(env_id, DEFAULT_RRT_NODES)
    if spec.kind == "rrt":
        return {"nodes": int(nodes)}
    replan = spec.params.get("replan_nodes") or REPLAN_NODES.get(env_id, DEFAULT_REPLAN_NODES)
    return {"nodes": int(RRT_NODES.get(env_id, DEFAULT_RRT_NODES)), "replan_nodes": int(replan)}


def _planner_parser(head: str, key: str) -> Callable[[str], PolicySpec | None]:
    def parse(t: str) -> PolicySpec | None:
        name, sep, tail = t.partition(":")
        if name != head:
            return None
        params = {key: _number(t, tail, int, 2)} if sep else {}
        return PolicySpec(t, t, head, {"action_type": "waypoint"}, params)

    return parse


def _build_rrt(spec: PolicySpec, env_id: str) -> Any:
    from ri_gym.baselines.expert import RIRRTExpert

    return NoPlanFallback(RIRRTExpert(**_planner_defaults(spec, env_id)))


def _build_replan(spec: PolicySpec, env_id: str) -> Any:
    from ri_gym.baselines.replan import ReplanningExpert

    return NoPlanFallback(ReplanningExpert(**_planner_defaults(spec, env_id)))


def _parse_heuristic(text: str) -> PolicySpec | None:
    """A scripted heuristic; ``RULE@shield`` puts it behind the chi^2 shield."""
    t = text.removesuffix(SHIELD_SUFFIX)
    spec = _parse_rule(t)
    if spec is None or t == text:
        return spec
    return PolicySpec(spec.text + SHIELD_SUFFIX, spec.name + SHIELD_SUFFIX, spec.kind,
                      dict(spec.env_kwargs), {**spec.params, "shield": True})


def _parse_rule(t: str) -> PolicySpec | None:
    head, sep, tail = t.partition(":")
    if t in ("never", "always"):
        return PolicySpec(t, t, "heuristic", {}, {"rule": t})
    if head == "periodic" and sep:
        k = _number(t, tail, int, 1)
        return PolicySpec(f"periodic:{k}", f"periodic:{k}", "heuristic", {},
                          {"rule": "periodic", "k": k})
    if head == "threshold" and sep:
        m = _number(t, tail, float, 0.0)
        if m <= 0:
            raise SpecError(f"policy spec {t!r}: the margin must be > 0")
        return PolicySpec(f"threshold:{m:g}", f"threshold:{m:g}", "heuristic", {},
                          {"rule": "threshold", "margin": m})
    return None


def _shielded(spec: PolicySpec, policy: Any) -> Any:
    """``policy`` behind the chi^2 shield when its spec asks for it (``@shield``)."""
    if not spec.params.get("shield"):
        return policy
    from ri_gym.evaluation.shield import ChiSquareShield

    return ChiSquareShield(policy)


def _build_heuristic(spec: PolicySpec, env_id: str) -> Any:
    return _shielded(spec, _build_rule(spec))


def _build_rule(spec: PolicySpec) -> Any:
    from ri_gym.baselines import heuristics

    rule = spec.params["rule"]
    if rule == "never":
        return heuristics.NeverSense()
    if rule == "always":
        return heuristics.AlwaysSense()
    if rule == "periodic":
        return heuristics.SenseEveryK(int(spec.params["k"]))
    return heuristics.ClearanceTriggered(margin=float(spec.params["margin"]))


#: A model spec ending in this draws its actions (``ModelPolicy(deterministic=False)``).
SAMPLE_SUFFIX = "@sample"
#: A model spec ending in this acts over the env's action masks (``ModelPolicy(masks=True)``).
MASK_SUFFIX = "@mask"
#: A model spec ending in this keeps every move chi^2-safe, sensing first when one is not
#: (:class:`ri_gym.evaluation.shield.ChiSquareShield`).
SHIELD_SUFFIX = "@shield"
#: The model suffixes and the parameter each sets.
MODEL_SUFFIXES = {SAMPLE_SUFFIX: "sample", MASK_SUFFIX: "mask", SHIELD_SUFFIX: "shield"}


def split_model_suffixes(text: str) -> tuple[str, list[str]]:
    """``(file, suffixes)`` of a model spec: ``m.zip@mask@sample`` -> ``("m.zip", [...])``.

    >>> split_model_suffixes("runs/a/model.zip@sample@mask")
    ('runs/a/model.zip', ['@mask', '@sample'])
    """
    found: list[str] = []
    while True:
        hit = next((sfx for sfx in MODEL_SUFFIXES if text.endswith(sfx) and sfx not in found),
                   None)
        if hit is None:
            return text, sorted(found)
        found.append(hit)
        text = text[: -len(hit)]


def _parse_model(t: str) -> PolicySpec | None:
    file, suffixes = split_model_suffixes(t)
    path = Path(file)
    if file.endswith(".zip") or (path.suffix == "" and Path(file + ".zip").is_file()):
        spec = _model_spec(t, path if file.endswith(".zip") else Path(file + ".zip"))
        if suffixes:
            spec = PolicySpec(spec.text, spec.name + "".join(suffixes), spec.kind,
                              dict(spec.env_kwargs),
                              {**spec.params, **{MODEL_SUFFIXES[x]: True for x in suffixes}})
        return spec
    return None


def _build_model(spec: PolicySpec, env_id: str) -> Any:
    policy = ModelPolicy(spec.params["path"], spec.params.get("vecnormalize"),
                         deterministic=not spec.params.get("sample", False),
                         masks=True if spec.params.get("mask") else None)
    return _shielded(spec, policy)


def _check_model(spec: PolicySpec, env_id: str, env: gym.Env, policy: Any) -> None:
    from ri_gym.evaluation.shield import ChiSquareShield

    inner: Any = policy.policy if isinstance(policy, ChiSquareShield) else policy
    model = inner.model
    for what, m_space, e_space in (
        ("observation", model.observation_space, env.observation_space),
        ("action", model.action_space, env.action_space),
    ):
        if not _spaces_fit(m_space, e_space):
            raise SpecError(
                f"model {spec.text!r} expects the {what} space {_space_text(m_space)}, "
                f"but {env_id} has {_space_text(e_space)}"
            )


def _parse_class(t: str) -> PolicySpec | None:
    head, sep, tail = t.partition(":")
    if not (sep and head and tail and "/" not in head and tail.isidentifier()
            and all(part.isidentifier() for part in head.split("."))):
        return None
    obj = _import_class(head, tail, t)
    env_kwargs = getattr(obj, "env_kwargs", None) or {}
    if not isinstance(env_kwargs, Mapping):
        raise SpecError(f"{t}: env_kwargs must be a dict, got {type(env_kwargs).__name__}")
    name = getattr(obj, "name", None)
    label = name if isinstance(name, str) and name else tail
    return PolicySpec(t, label, "class", dict(env_kwargs), {"module": head, "cls": tail})


def _build_user_class(spec: PolicySpec, env_id: str) -> Any:
    return _build_class(spec.params["module"], spec.params["cls"], spec.text)


for _kind in (
    SpecKind("rrt", _planner_parser("rrt", "nodes"), _build_rrt, "planner",
             _planner_defaults, form="rrt"),
    SpecKind("rrt-replan", _planner_parser("rrt-replan", "replan_nodes"), _build_replan,
             "planner", _planner_defaults, form="rrt-replan"),
    SpecKind("heuristic", _parse_heuristic, _build_heuristic, "heuristic",
             form="never, always, periodic:K, threshold:M (each [@shield])"),
    SpecKind("model", _parse_model, _build_model, "learned", check=_check_model,
             form="a model .zip", fallback=True),
    SpecKind("class", _parse_class, _build_user_class, "learned", form="module:Class",
             fallback=True),
):
    register_spec_kind(_kind)


def _import_module(module: str) -> Any:
    """Import ``module``, also from the working folder (as ``python -m`` would)."""
    import os
    import sys

    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        if cwd in sys.path or exc.name != module.split(".")[0]:
            raise
        sys.path.append(cwd)
        return importlib.import_module(module)


def _import_class(module: str, cls: str, text: str) -> Any:
    try:
        mod = _import_module(module)
    except ImportError as exc:
        raise SpecError(
            f"cannot import module {module!r} of policy spec {text!r}: {exc}"
        ) from None
    except Exception as exc:  # the user's module fails at import
        raise SpecError(f"importing {module!r} of policy spec {text!r} failed: "
                        f"{type(exc).__name__}: {exc}") from None
    obj = getattr(mod, cls, None)
    if obj is None:
        raise SpecError(f"module {module!r} has no {cls!r} (policy spec {text!r})")
    return obj


def _build_class(module: str, cls: str, text: str) -> Any:
    obj = _import_class(module, cls, text)
    try:
        policy = obj() if isinstance(obj, type) or callable(obj) else obj
    except Exception as exc:
        raise SpecError(f"building {text!r} with no arguments failed: "
                        f"{type(exc).__name__}: {exc}") from None
    if not (callable(getattr(policy, "reset", None)) and callable(policy)):
        raise SpecError(f"{text!r} is not a policy: it needs reset(view) and "
                        "__call__(obs, info)")
    return policy


def _number(text: str, value: str, kind: type, lower: float) -> Any:
    try:
        v = kind(value)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise SpecError(f"policy spec {text!r}: {value!r} is not {what}") from None
    if not (math.isfinite(float(v)) and v >= lower):
        raise SpecError(f"policy spec {text!r}: the value must be >= {lower:g}, got {value}")
    return v


def _model_spec(text: str, path: Path, name: str | None = None) -> PolicySpec:
    if not path.is_file():
        raise SpecError(f"model file {text!r} not found")
    meta = model_metadata(path)
    # reading the algorithm checks the file before anything runs
    detected = _algo_from_zip(path)
    algo = str(meta.get("algo") or detected or "sb3")
    env_kwargs = meta.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise SpecError(f"{path.with_suffix('.yml')}: env_kwargs must be a mapping")
    # a run's card names its training maps: the model runs on its env's own
    env_kwargs = evaluation_kwargs(env_kwargs)
    params: dict[str, Any] = {"path": str(path), "algo": algo.lower()}
    if meta.get("env_id") and str(meta["env_id"]) in ENV_SPECS:
        # what the training id's observation had by registration (RandomTasks' obs_task)
        # the model needs on any env
        registered = ENV_SPECS[str(meta["env_id"])][1]
        env_kwargs = {**{k: v for k, v in registered.items() if k.startswith("obs_")},
                      **env_kwargs}
    if meta.get("env_id"):
        params["env_id"] = str(meta["env_id"])
        params["card"] = str(meta.get("card", ""))
    if meta.get("shield"):  # trained behind the chi^2 shield: it acts behind it
        params["shield"] = True
    if meta.get("masks"):  # selected over the action masks: it acts over them
        params["mask"] = True
    vecnorm = meta.get("vecnormalize")
    if vecnorm:
        params["vecnormalize"] = str(path.parent / str(vecnorm))
    label = name or str(meta.get("name") or path.stem)
    return PolicySpec(text, label, "model", dict(env_kwargs), params)


def parse_spec(text: str) -> PolicySpec:
    """Parse one policy spec (see the module docstring): the first kind that claims it.

    Raises:
        SpecError: On an unknown form, a bad number or a missing model file.
    """
    t = str(text).strip()
    kinds = sorted(SPEC_KINDS.values(), key=lambda k: k.fallback)  # (a stable sort)
    for kind in kinds:
        spec = kind.parse(t)
        if spec is not None:
            return spec
    forms = ", ".join(k.form or k.name for k in kinds)
    raise SpecError(f"unknown policy spec {t!r} (expected {forms})")


def zoo_specs(zoo: str | Path, env_id: str) -> list[PolicySpec]:
    """Specs of the zoo models for ``env_id``: ``<zoo>/<EnvName>/<algo>.zip``, sorted.

    A missing zoo or env folder gives no specs.
    """
    folder = Path(zoo) / env_name(env_id)
    if not folder.is_dir():
        return []
    return [_model_spec(str(p), p) for p in sorted(folder.glob("*.zip"))]


# -------------------------------------------------------------------- checking
def _space_text(space: gym.Space) -> str:
    if isinstance(space, gym.spaces.Box):
        return f"Box{tuple(space.shape)}"
    return str(space)


def _spaces_fit(model_space: gym.Space, env_space: gym.Space) -> bool:
    if type(model_space) is not type(env_space):
        return False
    if isinstance(env_space, gym.spaces.Discrete):
        return bool(model_space.n == env_space.n)  # type: ignore[attr-defined]
    return tuple(model_space.shape or ()) == tuple(env_space.shape or ())


def check_env_fit(spec: PolicySpec, env_id: str, env_kwargs: Mapping[str, Any]) -> None:
    """Build ``spec``'s policy and its env once; check that they fit together.

    Raises:
        SpecError: If a model's spaces differ from the env's, or the policy cannot be
            built (bad model file, class that fails).
        ValueError: If the env keyword arguments are invalid (``EnvConfigError``).
    """
    trained_on = spec.params.get("env_id") if spec.kind == "model" else None
    if trained_on:
        trained_on = resolve_env_id(trained_on)
        if trained_on != env_id and trained_on not in GENERALIST_IDS:
            raise SpecError(
                f"model {spec.text!r} was trained on {trained_on} (its card "
                f"{spec.params.get('card') or 'beside it'}), not on {env_id}: evaluate it on "
                f"{trained_on}, or train one for {env_id}"
            )
    env = gym.make(env_id, **dict(env_kwargs))
    try:
        policy = spec.make(env_id)
        if spec.spec_kind.check is not None:
            spec.spec_kind.check(spec, env_id, env, policy)
    finally:
        env.close()


def parse_specs(texts: Sequence[str]) -> list[PolicySpec]:
    """Parse several specs; their names must be distinct.

    Raises:
        SpecError: On a bad spec or two specs with one name.
    """
    specs = [parse_spec(t) for t in texts]
    seen: dict[str, str] = {}
    for s in specs:
        if s.name in seen:
            raise SpecError(f"policy specs {seen[s.name]!r} and {s.text!r} share the name "
                            f"{s.name!r}")
        seen[s.name] = s.text
    return specs
