"""The benchmark's per-episode yardstick: arrival and SPC, each written once.

* **arrival**: the true robot is inside the goal box when the episode ends, and it did not
  crash. The env's termination (``success``) is the paper's: the *belief* reached the goal
  region. A plan that parks the belief's mean on the box's corner "succeeds" while the robot
  is outside about two times in three; arrival counts where the robot is.
* **SPC**, success weighted by cost, the analogue of SPL (Anderson et al. 2018, "On
  Evaluation of Embodied Navigation Agents"): ``arrival * c_ref / max(c, c_ref)`` with ``c``
  the episode's realised cost ``distance + alpha * bits`` and ``c_ref`` a fixed reference
  cost of the map at that alpha (the best plan known). A crash or a miss scores 0, an
  arrival at the reference cost 1, at twice the reference cost 0.5. Penalties do not enter
  ``c``: a crash is already 0.

>>> spc(True, 8.0, 8.0), spc(True, 16.0, 8.0), spc(False, 8.0, 8.0), spc(True, 4.0, 8.0)
(1.0, 0.5, 0.0, 1.0)
"""

from __future__ import annotations

import math

__all__ = ["arrival", "spc"]


def arrival(true_in_goal: bool, collision: bool) -> bool:
    """Whether the robot itself got there: truly inside the goal box at the end, no crash."""
    return bool(true_in_goal) and not bool(collision)


def spc(arrived: bool, cost: float, c_ref: float) -> float:
    """Success weighted by cost of one episode: ``arrived * c_ref / max(cost, c_ref)``.

    Args:
        arrived: :func:`arrival` of the episode.
        cost: Its realised cost ``distance + alpha * bits`` (penalties excluded), ``>= 0``.
        c_ref: The reference cost of its map and alpha, finite and ``> 0``.

    Raises:
        ValueError: If ``c_ref`` is not finite and positive, or ``cost`` is negative or NaN.
    """
    c_ref, cost = float(c_ref), float(cost)
    if not (math.isfinite(c_ref) and c_ref > 0.0):
        raise ValueError(f"the reference cost c_ref must be finite and > 0, got {c_ref!r}")
    if not cost >= 0.0:
        raise ValueError(f"an episode's cost must be >= 0, got {cost!r}")
    return c_ref / max(cost, c_ref) if arrived else 0.0
