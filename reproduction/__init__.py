"""The paper's reproduction: its three RI-RRT* experiments, their tables and figures.

:func:`ri_gym.reproduction.reproduce.reproduce` runs them (``ri-gym reproduce``);
:mod:`ri_gym.reproduction.report` writes the figures and Markdown;
:mod:`ri_gym.reproduction.wall_corridors`
builds the diagonal-wall corridor probes.
"""
