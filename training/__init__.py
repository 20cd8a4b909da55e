"""Stable-Baselines3 training on the ri_gym envs: shaping, demonstrations, the model zoo."""
