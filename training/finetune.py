"""Fine-tuning a cloned policy with PPO without losing it: critic warm-up, then a decaying KL.

Plain PPO started from a behaviour-cloned actor first moves the actor along the gradients
of an untrained critic: its advantages are noise, and the clone's success falls before
it can improve (docs/training.md, "Fine-tuning the clone"). :class:`CloneRegulariser` is an
SB3 callback that fixes both ends of that:

1. **Critic warm-up.** For the first ``critic_warmup`` timesteps the actor's parameters are
   frozen: PPO's updates fit only the value network, on the clone's own rollouts (on-policy,
   under the training reward), so the advantages are meaningful when the actor starts to
   move.
2. **A decaying pull toward the clone.** After each rollout, before PPO's update on it,
   ``kl_epochs`` passes over the rollout's states minimise
   ``beta_t * KL(pi_clone(.|s) || pi(.|s))``, where ``pi_clone`` is a frozen copy of the
   policy as training started (the clone) and ``beta_t`` falls linearly from ``kl_coef``
   at the end of the warm-up to 0 at ``critic_warmup + kl_decay`` timesteps. The actor
   is free to improve on the clone, and kept near it while the critic is young.

It works with any on-policy SB3 algorithm whose policy has ``get_distribution`` (PPO,
A2C), with discrete or continuous actions; list it after the cloning callback so that
the copy it takes is the clone::

    callback:
      - ri_gym.training.demonstrations.BehaviourCloning: {episodes: 60, dagger_rounds: 4}
      - ri_gym.training.finetune.CloneRegulariser: {critic_warmup: 20480, kl_coef: 1.0}

On a resumed run it rebuilds the clone's copy from ``start_model.zip`` in the run folder
(the evaluation callback saves it as training starts) when the run has one; otherwise
the model as resumed is the reference.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["CloneRegulariser", "kl_weight"]


def kl_weight(timesteps: int, warmup: int, coef: float, decay: int) -> float:
    """``beta_t``: 0 during the warm-up, then ``coef`` falling linearly to 0 over ``decay``.

    >>> [kl_weight(t, 100, 1.0, 200) for t in (0, 99, 100, 200, 300, 400)]
    [0.0, 0.0, 1.0, 0.5, 0.0, 0.0]
    """
    if timesteps < warmup or decay <= 0:
        return 0.0
    return float(coef) * max(0.0, 1.0 - (timesteps - warmup) / decay)


class CloneRegulariser(BaseCallback):
    """Critic warm-up with the actor frozen, then a decaying KL pull toward the clone.

    Args:
        critic_warmup: Timesteps during which only the critic learns (``0``: none).
        kl_coef: ``beta`` at the end of the warm-up (``0``: no KL term).
        kl_decay: Timesteps over which ``beta`` falls to 0.
        kl_epochs: Passes over each rollout's states per KL step.
        batch_size: Minibatch size of the KL step.
        learning_rate: Adam step size of the KL step (``None``: the model's current one).
        verbose: SB3 verbosity.
    """

    def __init__(
        self,
        critic_warmup: int = 20_480,
        kl_coef: float = 1.0,
        kl_decay: int = 100_000,
        kl_epochs: int = 2,
        batch_size: int = 256,
        learning_rate: float | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        for name, v in (("critic_warmup", critic_warmup), ("kl_decay", kl_decay),
                        ("kl_epochs", kl_epochs), ("batch_size", batch_size)):
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 0):
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
        if not (isinstance(kl_coef, (int, float)) and math.isfinite(kl_coef) and kl_coef >= 0):
            raise ValueError(f"kl_coef must be a finite number >= 0, got {kl_coef!r}")
        if batch_size == 0:
            raise ValueError("batch_size must be > 0")
        self.critic_warmup = int(critic_warmup)
        self.kl_coef = float(kl_coef)
        self.kl_decay = int(kl_decay)
        self.kl_epochs = int(kl_epochs)
        self.batch_size = int(batch_size)
        self.learning_rate = learning_rate
        self._reference: Any = None
        self._optimizer: th.optim.Optimizer | None = None
        self._frozen: list[th.nn.Parameter] = []
        self.last_kl = float("nan")
        #: The run folder (set by ``ri-gym train``): where ``start_model.zip`` is on resume.
        self.run_dir: Path | None = None

    # ---------------------------------------------------------------- the parts
    def _actor_parameters(self) -> list[th.nn.Parameter]:
        """The parameters only the actor uses (its MLP branch, its head, ``log_std``)."""
        policy: Any = self.model.policy
        params: list[th.nn.Parameter] = list(policy.action_net.parameters())
        params += list(policy.mlp_extractor.policy_net.parameters())
        if isinstance(getattr(policy, "log_std", None), th.nn.Parameter):
            params.append(policy.log_std)
        if not policy.share_features_extractor:
            params += list(policy.pi_features_extractor.parameters())
        return params

    def _freeze(self, frozen: bool) -> None:
        if frozen and not self._frozen:
            self._frozen = [p for p in self._actor_parameters() if p.requires_grad]
            for p in self._frozen:
                p.requires_grad_(False)
        elif not frozen and self._frozen:
            for p in self._frozen:
                p.requires_grad_(True)
            self._frozen = []
            self.logger.record("finetune/actor_released_at", int(self.model.num_timesteps))

    def _reference_policy(self) -> Any:
        """A frozen copy of the policy training started from (the clone)."""
        start = None if self.run_dir is None else Path(self.run_dir) / "start_model.zip"
        if self.model.num_timesteps > 0 and start is not None and start.is_file():
            loaded = type(self.model).load(str(start), device=self.model.device)
            reference = loaded.policy
        else:
            reference = copy.deepcopy(self.model.policy)
        reference.set_training_mode(False)
        for p in reference.parameters():
            p.requires_grad_(False)
        return reference

    # ---------------------------------------------------------------- SB3 hooks
    def _on_training_start(self) -> None:
        if not hasattr(self.model.policy, "get_distribution"):
            raise ValueError("CloneRegulariser needs an on-policy actor-critic (PPO, A2C)")
        self._reference = self._reference_policy()
        self._freeze(self.model.num_timesteps < self.critic_warmup)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        t = int(self.model.num_timesteps)
        if t >= self.critic_warmup:
            self._freeze(False)
        beta = kl_weight(t, self.critic_warmup, self.kl_coef, self.kl_decay)
        self.logger.record("finetune/kl_coef", beta)
        if beta > 0.0 and self.kl_epochs > 0:
            self.last_kl = self._kl_step(beta)
            self.logger.record("finetune/kl", self.last_kl)

    def _on_training_end(self) -> None:
        self._freeze(False)

    # ---------------------------------------------------------------- the KL step
    def _kl_step(self, beta: float) -> float:
        """``kl_epochs`` passes of ``beta * KL(pi_clone || pi)`` over the rollout's states."""
        model: Any = self.model
        policy: Any = model.policy
        buffer = model.rollout_buffer
        obs = buffer.observations
        obs_t = th.as_tensor(obs.reshape((-1, *policy.observation_space.shape)),
                            device=policy.device)
        actor = self._actor_parameters()
        if self._optimizer is None:
            lr = (self.learning_rate if self.learning_rate is not None
                  else float(policy.optimizer.param_groups[0]["lr"]))
            self._optimizer = th.optim.Adam(actor, lr=lr)
        elif self.learning_rate is None:
            for group in self._optimizer.param_groups:
                group["lr"] = float(policy.optimizer.param_groups[0]["lr"])
        with th.no_grad():
            target = self._reference.get_distribution(obs_t)
        rng = np.random.default_rng(int(self.model.num_timesteps))
        n = obs_t.shape[0]
        total, count = 0.0, 0
        policy.set_training_mode(True)
        for _ in range(self.kl_epochs):
            order = rng.permutation(n)
            for start in range(0, n, self.batch_size):
                idx = th.as_tensor(order[start:start + self.batch_size], device=policy.device)
                dist = policy.get_distribution(obs_t[idx])
                kl = _kl(target, dist, idx).mean()
                loss = beta * kl
                self._optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(actor, model.max_grad_norm)
                self._optimizer.step()
                total += float(kl.detach()) * len(idx)
                count += len(idx)
        policy.set_training_mode(False)
        return total / max(count, 1)


def _kl(target: Any, dist: Any, idx: th.Tensor) -> th.Tensor:
    """``KL(target[idx] || dist)`` per state, for SB3's categorical or Gaussian distributions."""
    p, q = target.distribution, dist.distribution
    if isinstance(p, th.distributions.Categorical):
        sub = th.distributions.Categorical(logits=p.logits[idx])
        return th.distributions.kl_divergence(sub, q)
    sub_n = th.distributions.Normal(p.loc[idx], p.scale[idx])
    return th.distributions.kl_divergence(sub_n, q).sum(dim=-1)
