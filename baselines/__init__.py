"""Baselines: RI-RRT*, its plans, the plan-following expert and sensing heuristics."""
