"""The paper's reproduction: its three RI-RRT* experiments, their tables and figures.

:func:`reproduction.reproduce.reproduce` runs them (``ri-gym reproduce``);
:mod:`reproduction.report` writes the figures and Markdown; :mod:`reproduction.wall_corridors`
builds the diagonal-wall corridor probes.
"""
