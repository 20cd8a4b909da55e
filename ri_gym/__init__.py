"""ri-gym: a Gymnasium benchmark for learned sensing policies.

A robot crosses a known map under stochastic drift and pays for every metre it
travels and for every bit it senses (the rationally inattentive cost of Stefan et
al., "Rationally Inattentive Path-Planning via RRT*").
"""

__version__ = "0.1.0"

from ri_gym.envs import register_envs as _register_envs  # noqa: E402

_register_envs()  # the one import side effect: register the ri_gym/* Gymnasium ids
