"""The policy interface every sensing policy follows, what it may see, and model adapters.

A policy maps ``(obs, info)`` to an action of the env's action space. Before each
episode's first action, :func:`ri_gym.evaluation.rollout` calls ``policy.reset(view)``
with an :class:`AgentView` of the env *after* its reset (so that a policy sees the
episode's map, which changes at every reset in ``RandomObstacles-v0``).

**What a policy is told** is what an agent may know: the observation; the belief mean
and covariance (``info["belief_mean"]``, ``info["belief_cov"]``) and the step's own
accounting (``distance``, ``bits``, ``cost``, ...), through :func:`agent_info`, which
drops every key that begins with ``true_`` (the true position and what is derived from
it are for analysis only); and, through the :class:`AgentView`, the known map, the
action encoding and the model's parameters (``W``, ``alpha``, the sense levels). The
view exposes no true state. (Python cannot stop code that reaches into private
attributes; a policy that does so is not evaluated fairly, by construction.)

Scripted policies read the belief from ``info`` and the map from the view; learned ones
read ``obs``. Policies in this package: :class:`RandomPolicy` and :class:`SB3Policy`
(any model with ``predict``); the heuristics and the RI-RRT* expert live in
:mod:`baselines`.

>>> import gymnasium as gym
>>> import ri_gym
>>> env = gym.make("ri_gym/DiagonalWall-v0")
>>> policy = RandomPolicy(seed=0)
>>> obs, info = env.reset(seed=0)
>>> policy.reset(AgentView(env))
>>> env.action_space.contains(policy(obs, agent_info(info)))
True
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from ri_gym.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from numpy.typing import ArrayLike

    from ri_gym.envs.config import EnvConfig
    from ri_gym.envs.features import GeodesicField
    from ri_gym.envs.ri_env import RIEnv
    from ri_gym.maps import Map

__all__ = [
    "TRUTH_PREFIX",
    "AgentView",
    "Policy",
    "RandomPolicy",
    "SB3Policy",
    "agent_info",
    "unwrap_ri_env",
]

#: ``info`` keys that begin with this carry the true state: for analysis, never a policy.
TRUTH_PREFIX = "true_"


def agent_info(info: Mapping[str, Any]) -> dict[str, Any]:
    """``info`` without the truth: every key that begins with :data:`TRUTH_PREFIX` dropped.

    >>> agent_info({"bits": 1.0, "true_position": [0.0, 0.0]})
    {'bits': 1.0}
    """
    return {k: v for k, v in info.items() if not k.startswith(TRUTH_PREFIX)}


def unwrap_ri_env(env: gym.Env) -> RIEnv:
    """The :class:`ri_gym.envs.RIEnv` under any wrappers.

    Raises:
        ValueError: If ``env`` is not an ri_gym env.
    """
    from ri_gym.envs.ri_env import RIEnv

    base = env.unwrapped
    if not isinstance(base, RIEnv):
        raise ValueError(f"expected an ri_gym env, got {type(base).__name__}")
    return base


class AgentView:
    """What a policy may know of an env: its spaces, the known map and the model.

    Args:
        env: An ri_gym env (any wrappers), already reset for the episode.
        seed: The episode's reset seed, when known (:func:`ri_gym.evaluation.rollout`
            passes it): a policy that draws its actions seeds its generator from it.

    The spaces are those of ``env`` as wrapped (what the policy's actions go through);
    everything else comes from the underlying :class:`~ri_gym.envs.RIEnv`.
    """

    __slots__ = ("_env", "action_space", "observation_space", "seed")

    def __init__(self, env: gym.Env, seed: int | None = None) -> None:
        self._env = unwrap_ri_env(env)
        self.action_space: gym.Space = env.action_space
        self.observation_space: gym.Space = env.observation_space
        self.seed = seed

    # ------------------------------------------------------------- the model
    @property
    def map(self) -> Map:
        """This episode's known map."""
        return self._env.map

    @property
    def config(self) -> EnvConfig:
        """The env's configuration (action type, sense levels, ...)."""
        return self._env.config

    @property
    def dim(self) -> int:
        """Dimension of the configuration space."""
        return self._env.dim

    @property
    def alpha(self) -> float:
        """Weight of one bit [m/bit]."""
        return self._env.alpha

    @property
    def W(self) -> FloatArray:
        """Process-noise intensity per metre (a copy)."""
        return self._env.W.copy()

    @property
    def step_length(self) -> float:
        """Length of one move [m]."""
        return self._env.step_length

    @property
    def chi2(self) -> float:
        """The chi^2 threshold of the safety ellipse."""
        return self._env.chi2

    @property
    def n_levels(self) -> int:
        """Number of sense levels, "don't sense" (level 0) included."""
        return self._env.n_levels

    @property
    def n_headings(self) -> int:
        """Number of discrete headings, "stay" included."""
        return self._env.n_headings

    # ------------------------------------------------------ the action encoding
    def moves(self) -> list[FloatArray]:
        """The displacement of each discrete heading [m]."""
        return self._env.moves()

    def command(self, action: Any) -> tuple[FloatArray, FloatArray | None]:
        """The move and the sense target ``action`` commands (:meth:`ri_gym.envs.RIEnv.command`)."""
        return self._env.command(action)

    def discrete_action(self, heading: int, level: int) -> int:
        """The discrete action for a heading index and a sense-level index."""
        return self._env.discrete_action(heading, level)

    def level_target(self, level: int, P_prior: FloatArray) -> FloatArray | None:
        """The covariance sense level ``level`` targets from the prior ``P_prior``."""
        return self._env.level_target(level, P_prior)

    def sense_options(self, P_prior: FloatArray) -> list[tuple[float, int, FloatArray]]:
        """``(bits, level, realised posterior)`` of every sense level from ``P_prior``.

        Levels ``1 .. n_levels - 1``, in level order: the posterior is the largest ``Q``
        under both ``P_prior`` and the level's target
        (:func:`ri_gym.envs.belief.realisable_posterior`, as the env's sense takes it) and
        the bits its information cost (:func:`ri_gym.information.info_cost`).
        """
        from ri_gym.envs.belief import realisable_posterior
        from ri_gym.information import info_cost

        options = []
        for level in range(1, self.n_levels):
            target = self.level_target(level, P_prior)
            assert target is not None
            Q = realisable_posterior(P_prior, target)
            options.append((float(info_cost(P_prior, Q)), level, Q))
        return options

    def moves_safe(self, mean: FloatArray, cov: FloatArray,
                   headings: ArrayLike | None = None) -> np.ndarray:
        """Whether each heading's move from the belief ``(mean, cov)`` is chi^2-safe.

        The move without a sense, ``(x, P) -> (x + u, P + |u| W)``, under the map's
        :meth:`~ri_gym.geometry.CollisionChecker.edges_safe` (the check RI-RRT* plans
        with), one batched check; "stay" is always safe. For one heading ``cov`` may be a
        stack ``(k, d, d)``: the move is checked from each covariance.

        Args:
            mean: Belief mean.
            cov: Belief covariance.
            headings: Heading indices to check (``None``: all, in heading order).

        Returns:
            ``bool`` array, one entry per checked heading.
        """
        moves = np.asarray(self.moves(), dtype=np.float64)
        if headings is not None:
            moves = moves[np.asarray(headings, dtype=np.intp)]
        return self.displacements_safe(mean, cov, moves)

    def displacements_safe(self, mean: FloatArray, cov: FloatArray,
                           moves: FloatArray) -> np.ndarray:
        """Whether each displacement of ``moves`` ``(k, d)`` [m] from ``(mean, cov)`` is safe.

        :meth:`moves_safe` for any moves (a continuous action's, turned or shortened): the
        move without a sense under the map's sweep check, one batched check; a zero move
        is safe. ``cov`` is one covariance ``(d, d)`` or one per move ``(k, d, d)``.
        """
        moves = np.asarray(moves, dtype=np.float64)
        lengths = np.linalg.norm(moves, axis=-1)
        W = self.W
        safe = self.map.checker.edges_safe(mean, cov, mean + moves,
                                           cov + lengths[:, None, None] * W, W)
        return np.asarray(safe, dtype=bool) | (lengths == 0)

    def waypoint_action(self, target: FloatArray, cov: FloatArray | None) -> np.ndarray:
        """A waypoint action: go to ``target``, then sense to ``cov`` (``None``: no sense)."""
        return self._env.waypoint_action(target, cov)

    def action_masks(self) -> np.ndarray:
        """Which discrete actions change something now (:meth:`ri_gym.envs.RIEnv.action_masks`)."""
        return self._env.action_masks()

    # ------------------------------------------------------ map-derived features
    def geodesic_field(self) -> GeodesicField:
        """The geodesic cost-to-go of this episode's map."""
        return self._env.geodesic_field()

    def route_field(self, points: FloatArray, offsets: FloatArray) -> GeodesicField:
        """The cost-to-go toward a route (:meth:`ri_gym.envs.RIEnv.route_field`)."""
        return self._env.route_field(points, offsets)

    def observe(self, mean: FloatArray, cov: FloatArray) -> np.ndarray:
        """The observation the env would give for the belief ``(mean, cov)``."""
        return self._env.observe(mean, cov)

    def observation_names(self) -> list[str]:
        """Name of each observation entry, in order."""
        return self._env.observation_names()


@runtime_checkable
class Policy(Protocol):
    """What :func:`ri_gym.evaluation.rollout` drives: resettable, ``(obs, info) -> action``."""

    def reset(self, view: AgentView) -> None:
        """Prepare for a new episode (the env is already reset; ``view`` shows its map)."""
        ...

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The action for this observation and the agent's info (see :func:`agent_info`)."""
        ...


class RandomPolicy:
    """Uniformly random actions from the env's action space, seeded.

    Args:
        seed: Seed of the policy's own generator.
    """

    name = "random"

    def __init__(self, seed: int = 0) -> None:
        self._seed = seed
        self._space: gym.Space | None = None
        self._episode = 0

    def reset(self, view: AgentView) -> None:
        """Seed the action space for this episode (deterministic per episode index)."""
        self._space = view.action_space
        self._space.seed(self._seed + self._episode)
        self._episode += 1

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """A uniformly random action."""
        if self._space is None:
            raise RuntimeError("call reset(view) before the first action")
        return self._space.sample()


def _categorical_actor(model: Any) -> _CategoricalActor | None:
    """The fast actor of an SB3 actor-critic over ``Discrete`` actions, or ``None``.

    ``None`` for any other model (DQN, ``Box`` actions, non-flat observations).
    """
    policy: Any = getattr(model, "policy", None)
    dist = type(getattr(policy, "action_dist", None)).__name__
    space = getattr(policy, "observation_space", None)
    if dist not in ("CategoricalDistribution", "MaskableCategoricalDistribution") or not all(
            hasattr(policy, a) for a in ("mlp_extractor", "action_net", "pi_features_extractor")
    ) or not (isinstance(space, gym.spaces.Box) and len(space.shape) == 1):
        return None
    return _CategoricalActor(policy)


class _CategoricalActor:
    """The actor of an SB3 ``ActorCriticPolicy`` over ``Discrete`` actions, without ``predict``.

    :meth:`logits` is the forward pass of ``policy.get_distribution`` (the actor's
    features, its MLP, ``action_net``). For the plain ``MlpPolicy`` (flatten, then
    ``Linear`` and ``Tanh``/``ReLU`` layers) it calls the same torch functions on the same
    weights without the module machinery, and checks at construction that it gives the
    modules' logits bit for bit on a probe observation (else it uses the modules).
    :meth:`probabilities` is the normalisation of torch's ``Categorical`` (masked logits
    set to ``-1e8`` first, as sb3-contrib's masking does). :meth:`mode` is their argmax,
    ``predict(obs, deterministic=True)``'s action (the tests check it on rollout states),
    read from the logits when the top two allowed ones are far enough apart for the
    float32 normalisation to keep their order, else from the probabilities.
    """

    #: The allowed logits' top-two gap above which their order survives the normalisation.
    MARGIN = 1e-3

    def __init__(self, policy: Any) -> None:
        import torch

        self._policy = policy
        self._layers = self._plain_layers(policy)
        if self._layers is not None:
            probe = np.linspace(-1.0, 1.0, int(policy.observation_space.shape[0]),
                                dtype=np.float32)
            if not np.array_equal(self._direct(probe), self._modules(probe)):
                self._layers = None
        self._neg = torch.tensor(-1e8)

    @staticmethod
    def _plain_layers(policy: Any) -> list[Any] | None:
        """``[(weight, bias) | torch.tanh | torch.relu, ...]`` of a plain MLP actor."""
        import torch
        from stable_baselines3.common.torch_layers import FlattenExtractor

        if type(policy.pi_features_extractor) is not FlattenExtractor or \
                type(policy.action_net) is not torch.nn.Linear or policy.device.type != "cpu":
            return None
        net = getattr(policy.mlp_extractor, "policy_net", None)
        if not isinstance(net, torch.nn.Sequential):
            return None
        layers: list[Any] = []
        for layer in net:
            if type(layer) is torch.nn.Linear:
                layers.append((layer.weight, layer.bias))
            elif type(layer) in (torch.nn.Tanh, torch.nn.ReLU):
                layers.append(torch.tanh if type(layer) is torch.nn.Tanh else torch.relu)
            else:
                return None
        layers.append((policy.action_net.weight, policy.action_net.bias))
        return layers

    def _direct(self, obs: Any) -> np.ndarray:
        import torch
        from torch.nn.functional import linear

        assert self._layers is not None
        with torch.inference_mode():
            x = torch.from_numpy(np.asarray(obs, dtype=np.float32).reshape(1, -1))
            for layer in self._layers:
                x = linear(x, layer[0], layer[1]) if isinstance(layer, tuple) else layer(x)
            return x[0].numpy().copy()

    def _modules(self, obs: Any) -> np.ndarray:
        import torch
        from stable_baselines3.common.policies import BaseModel

        policy = self._policy
        with torch.inference_mode():
            x = torch.as_tensor(np.asarray(obs, dtype=np.float32).reshape(1, -1),
                                device=policy.device)
            features = BaseModel.extract_features(policy, x, policy.pi_features_extractor)
            logits = policy.action_net(policy.mlp_extractor.forward_actor(features))
            return logits[0].cpu().numpy()

    def logits(self, obs: Any) -> np.ndarray:
        """The actor's logits at ``obs`` (float32)."""
        return self._direct(obs) if self._layers is not None else self._modules(obs)

    def probabilities(self, obs: Any, masks: np.ndarray | None) -> np.ndarray:
        """Each action's probability at ``obs``, the actions outside ``masks`` at 0."""
        import torch

        with torch.inference_mode():
            logits = torch.from_numpy(self.logits(obs)).reshape(1, -1)
            if masks is not None:
                allowed = torch.as_tensor(np.asarray(masks, dtype=bool).reshape(1, -1))
                logits = torch.where(allowed, logits, self._neg.to(logits.dtype))
            logits = logits - logits.logsumexp(dim=-1, keepdim=True)
            return torch.softmax(logits, dim=-1)[0].numpy()

    def mode(self, obs: Any, masks: np.ndarray | None) -> int:
        """The likeliest allowed action: ``argmax`` of :meth:`probabilities`."""
        logits = self.logits(obs)
        allowed = logits if masks is None else np.where(masks, logits, -np.inf)
        if allowed.size > 1:
            top2 = np.partition(allowed, -2)[-2:]
            if top2[1] - top2[0] > self.MARGIN * max(1.0, abs(float(top2[1]))):
                return int(np.argmax(allowed))
        return int(np.argmax(self.probabilities(obs, masks)))


class SB3Policy:
    """Adapter for Stable-Baselines3 models (anything with ``predict(obs, deterministic)``).

    Args:
        model: The trained model.
        deterministic: Use the deterministic action (the mode of the policy). ``False``
            draws each action from the policy's distribution with a NumPy generator
            seeded at every reset from the episode's seed (``numpy.random.default_rng(
            [view.seed, 1])``; seed 0 when the view has none), not from torch's global
            one, so the same seeds give the same episodes. Drawing needs an
            actor-critic policy (PPO, A2C) over ``Discrete`` or ``Box`` actions; a
            ``Box`` draw is clipped to the action space, as ``predict`` clips.
        masks: Restrict the actions to the env's masks (:meth:`AgentView.action_masks`:
            no action that changes nothing). ``None`` (default): when the model's
            ``predict`` takes ``action_masks`` (sb3-contrib's ``MaskablePPO``, which got
            them in training). ``True`` masks any actor-critic model over ``Discrete``
            actions: the mode, or the draw, of its distribution over the allowed actions
            (a decoding choice for a model trained without masks). ``False``: never.
    """

    name = "sb3"

    def __init__(self, model: Any, deterministic: bool = True,
                 masks: bool | None = None) -> None:
        if not callable(getattr(model, "predict", None)):
            raise ValueError(f"{type(model).__name__} has no predict(obs) method")
        has_dist = callable(getattr(getattr(model, "policy", None), "get_distribution", None))
        if not deterministic and not has_dist:
            raise ValueError(f"{type(model).__name__} has no action distribution to draw "
                             "from (use deterministic=True)")
        takes_masks = "action_masks" in inspect.signature(model.predict).parameters
        if masks and not takes_masks and not has_dist:
            raise ValueError(f"{type(model).__name__} has no action distribution to mask")
        self.model = model
        self.deterministic = deterministic
        self._discrete = False
        self._space: gym.Space | None = None
        self._rng = np.random.default_rng([0, 1])
        self._masked = takes_masks if masks is None else bool(masks)
        self._native = takes_masks  # predict and get_distribution take the masks
        self._view: AgentView | None = None
        self._probs = _categorical_actor(model)

    @property
    def masked(self) -> bool:
        """Whether the actions are restricted to the env's action masks."""
        return self._masked

    def reset(self, view: AgentView) -> None:
        """Remember whether actions must be plain integers; seed the draws."""
        self._discrete = isinstance(view.action_space, gym.spaces.Discrete)
        self._space = view.action_space
        self._view = view
        seed = getattr(view, "seed", None)
        self._rng = np.random.default_rng([0 if seed is None else int(seed), 1])

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The model's action."""
        masks = self._masks()
        if self.deterministic and self._discrete and self._probs is not None:
            return self._probs.mode(obs, masks)  # the likeliest (allowed) action
        if not self.deterministic or (masks is not None and not self._native):
            return self._draw(obs, masks)
        if masks is None:
            action, _ = self.model.predict(obs, deterministic=True)
        else:
            action, _ = self.model.predict(obs, deterministic=True, action_masks=masks)
        if self._discrete:
            return int(np.asarray(action).reshape(-1)[0])
        return action

    def action_probabilities(self, obs: Any, masks: np.ndarray | None = None) -> np.ndarray:
        """The policy's probability of each discrete action at ``obs``, over ``masks``.

        For an actor-critic model over ``Discrete`` actions (PPO, A2C, MaskablePPO): the
        softmax of its logits, the excluded actions' set to 0 (``masks``: allowed
        actions, ``None`` for all). :class:`~ri_gym.evaluation.shield.ChiSquareShield`
        reads it to pick the likeliest safe action.

        Raises:
            ValueError: For a model with no categorical actor (DQN, ``Box`` actions).
        """
        if self._probs is None:
            raise ValueError(f"{type(self.model).__name__} has no categorical actor "
                             "to read action probabilities from")
        return np.asarray(self._probs.probabilities(obs, masks), dtype=np.float64)

    def _masks(self) -> np.ndarray | None:
        """The env's action masks, for a model that takes them (``None`` otherwise)."""
        if not self._masked:
            return None
        if self._view is None:
            raise ValueError("a masked policy needs reset(view) before its first action")
        if not self._discrete:
            raise ValueError(f"action masks need Discrete actions, not {self._space}")
        return self._view.action_masks()

    def _draw(self, obs: Any, masks: np.ndarray | None = None) -> Any:
        """An action from the policy's distribution at ``obs``, over the allowed actions.

        Drawn with ``_rng``, or its mode when the policy is deterministic (the masked
        mode of a model trained without masks).
        """
        import torch

        policy = self.model.policy
        with torch.no_grad():
            tensor, _ = policy.obs_to_tensor(obs)
            if masks is not None and self._native:
                dist = policy.get_distribution(tensor, action_masks=masks).distribution
            else:
                dist = policy.get_distribution(tensor).distribution
        if self._discrete:
            p = dist.probs[0].cpu().numpy().astype(np.float64)
            if masks is not None:
                p = np.where(masks, p, 0.0)
                if not p.sum() > 0:  # all the allowed mass underflowed: uniform over them
                    p = masks.astype(np.float64)
            if self.deterministic:
                return int(np.argmax(p))  # masked entries are 0 and some allowed one is not
            return int(self._rng.choice(p.size, p=p / p.sum()))
        if isinstance(self._space, gym.spaces.Box) and hasattr(dist, "stddev"):
            mean = dist.mean[0].cpu().numpy().astype(np.float64)
            std = dist.stddev[0].cpu().numpy().astype(np.float64)
            a = mean + std * self._rng.standard_normal(mean.shape)
            return np.clip(a, self._space.low, self._space.high).astype(self._space.dtype)
        raise ValueError(f"cannot draw actions for {self._space} from "
                         f"{type(dist).__name__}")
