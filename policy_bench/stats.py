"""Statistics of the benchmark, as the field reports them (Agarwal et al., NeurIPS 2021).

"Deep RL at the edge of the statistical precipice" asks for interval estimates, not
point estimates: every metric here is reported with a 95 % percentile-bootstrap
confidence interval (:func:`scipy.stats.bootstrap`), the interquartile mean (IQM: the
mean of the middle 50 %, :func:`scipy.stats.trim_mean` with 0.25) beside the mean, and,
against a baseline run on the *same* seeds, the mean paired difference with its CI and
the probability of improvement ``P(X > Y)`` (ties count one half) with its CI.

Every bootstrap draws from ``np.random.default_rng(BOOTSTRAP_SEED)``, fresh per call, so
the same episodes give the same numbers wherever they are computed (locally or after a
Ray run). The ``rliable`` package is not used.

>>> s = summarise([{"success": True, "arrival": True, "collision": False, "truncated": False,
...                 "cost": c, "spc": 1.0 / c, "distance": c, "bits": 0.0, "ret": -c,
...                 "steps": 3, "senses": 0, "policy_seconds": 0.1} for c in (1.0, 2.0, 3.0, 4.0)])
>>> s["episodes"], s["cost_mean"], s["cost_iqm"], s["success_rate"]
(4, 2.5, 2.5, 1.0)
>>> s["cost_mean_low"] <= 2.5 <= s["cost_mean_high"]
True
"""

from __future__ import annotations

import inspect
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats as sps

__all__ = [
    "BOOTSTRAP_SEED",
    "CONFIDENCE",
    "N_RESAMPLES",
    "RATE_METRICS",
    "VALUE_METRICS",
    "bootstrap_ci",
    "iqm",
    "mean_difference_ci",
    "paired_comparison",
    "paired_differences",
    "runs_bootstrap_ci",
    "summarise",
]

BOOTSTRAP_SEED = 20211206  # the precipice paper's NeurIPS date: any fixed seed will do
CONFIDENCE = 0.95
N_RESAMPLES = 2000

#: Per-episode booleans reported as rates: (column prefix, record key).
RATE_METRICS: tuple[tuple[str, str], ...] = (
    ("success", "success"),
    ("arrival", "arrival"),
    ("collision", "collision"),
    ("timeout", "truncated"),
)
#: Per-episode values reported as mean and IQM: (column prefix, record key, successes only).
VALUE_METRICS: tuple[tuple[str, str, bool], ...] = (
    ("spc", "spc", False),
    ("cost", "cost", False),
    ("distance", "distance", False),
    ("bits", "bits", False),
    ("success_cost", "cost", True),
    ("success_distance", "distance", True),
    ("success_bits", "bits", True),
    ("return", "ret", False),
    ("steps", "steps", False),
    ("senses", "senses", False),
    ("policy_seconds", "policy_seconds", False),
)
#: Paired differences to the baseline: (column prefix, record key).
PAIRED_METRICS: tuple[tuple[str, str], ...] = (
    ("success", "success"),
    ("arrival", "arrival"),
    ("spc", "spc"),
    ("cost", "cost"),
    ("distance", "distance"),
    ("bits", "bits"),
    ("return", "ret"),
)

_NAN = float("nan")
_RNG_KEYWORD = "rng" if "rng" in inspect.signature(sps.bootstrap).parameters else "random_state"


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


def iqm(x: Any, axis: int = -1) -> Any:
    """Interquartile mean: the mean of the middle 50 % (``trim_mean(x, 0.25)``)."""
    return sps.trim_mean(x, 0.25, axis=axis)


def bootstrap_ci(
    values: Sequence[float] | np.ndarray,
    statistic: Callable[..., Any] = _mean,
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
) -> tuple[float, float]:
    """The percentile-bootstrap CI of ``statistic`` over ``values``, seeded.

    Fewer than two values give ``(nan, nan)``; constant values give ``(v, v)``.
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size < 2 or not np.all(np.isfinite(x)):
        return _NAN, _NAN
    if np.all(x == x[0]):
        v = float(statistic(x))
        return v, v
    kwargs = {_RNG_KEYWORD: np.random.default_rng(BOOTSTRAP_SEED)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sps.bootstrap((x,), statistic, n_resamples=n_resamples, vectorized=True,
                            confidence_level=confidence, method="percentile", **kwargs)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def mean_difference_ci(
    a: Sequence[float] | np.ndarray,
    b: Sequence[float] | np.ndarray,
    *,
    confidence: float = CONFIDENCE,
) -> tuple[float, float, float]:
    """``mean(a) - mean(b)`` of two independent samples, with Welch's t interval.

    For a handful of values each (training seeds of two recipes): Welch's interval keeps
    its coverage there, where a percentile bootstrap of three values against three covers
    about 80 % at a nominal 95 %.

    Returns:
        ``(difference, low, high)``; ``(difference, nan, nan)`` when a sample has fewer
        than two values; ``(difference, difference, difference)`` when both are constant.

    Raises:
        ValueError: If a sample is empty, a value is not finite, or ``confidence`` is not
            in ``(0, 1)``.

    >>> d, lo, hi = mean_difference_ci([3.0, 4.0, 5.0], [1.0, 2.0, 3.0])
    >>> d, lo <= d <= hi
    (2.0, True)
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.size == 0 or y.size == 0:
        raise ValueError("both samples need at least one value")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("sample values must be finite")
    diff = float(x.mean() - y.mean())
    if x.size < 2 or y.size < 2:
        return diff, _NAN, _NAN
    vx, vy = float(x.var(ddof=1)) / x.size, float(y.var(ddof=1)) / y.size
    se = math.sqrt(vx + vy)
    if se == 0.0:
        return diff, diff, diff
    df = (vx + vy) ** 2 / (vx**2 / (x.size - 1) + vy**2 / (y.size - 1))
    half = float(sps.t.ppf(0.5 + confidence / 2.0, df)) * se
    return diff, diff - half, diff + half


def runs_bootstrap_ci(
    runs: Sequence[Sequence[float] | np.ndarray],
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
) -> tuple[float, float, float]:
    """The mean over training runs of each run's mean, with a two-level bootstrap CI.

    A recipe's result is a mean over its training seeds, and each seed's over its
    episodes. One resample draws as many runs as there are, with replacement, then, for
    each run drawn, its episodes with replacement (a fresh draw each time a run is drawn
    again); the statistic is the mean of the drawn runs' means. The percentile interval
    of that statistic counts both the spread between training seeds and each seed's
    episode noise, where pooling the episodes of every seed would count the second alone
    (with three seeds the interval is wide: the run level has ten distinct draws).
    Seeded as :func:`bootstrap_ci`.

    Returns:
        ``(mean, low, high)``; ``(mean, nan, nan)`` with fewer than two runs.

    Raises:
        ValueError: If a run has no values or a value is not finite.

    >>> m, lo, hi = runs_bootstrap_ci([[0.1, 0.3], [0.2, 0.2], [0.5, 0.1]])
    >>> round(m, 6), lo <= m <= hi
    (0.233333, True)
    """
    groups = [np.asarray(r, dtype=np.float64).ravel() for r in runs]
    if not groups or any(g.size == 0 for g in groups):
        raise ValueError("every run needs at least one value")
    if not all(np.all(np.isfinite(g)) for g in groups):
        raise ValueError("run values must be finite")
    mean = float(np.mean([g.mean() for g in groups]))
    n_runs = len(groups)
    if n_runs < 2:
        return mean, _NAN, _NAN
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    picks = rng.integers(n_runs, size=(n_resamples, n_runs))
    means = np.empty((n_resamples, n_runs))
    for r, g in enumerate(groups):
        where = picks == r
        k = int(where.sum())
        if k:  # one episode resample of run r for every time it is drawn
            means[where] = g[rng.integers(g.size, size=(k, g.size))].mean(axis=1)
    stat = means.mean(axis=1)
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(stat, [tail, 100.0 - tail])
    return mean, float(low), float(high)


def _value(x: float) -> float:
    return float(x) if math.isfinite(float(x)) else _NAN


def _describe(prefix: str, x: np.ndarray, out: dict[str, float], with_iqm: bool) -> None:
    mean = float(np.mean(x)) if x.size else _NAN
    out[f"{prefix}_mean"] = mean
    out[f"{prefix}_mean_low"], out[f"{prefix}_mean_high"] = bootstrap_ci(x)
    if with_iqm:
        out[f"{prefix}_iqm"] = float(iqm(x)) if x.size else _NAN
        out[f"{prefix}_iqm_low"], out[f"{prefix}_iqm_high"] = bootstrap_ci(x, iqm)


def summarise(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Rates, means and IQMs with bootstrap CIs over the episode records.

    Columns: ``episodes``; ``<rate>_rate`` with ``_low``/``_high`` for success,
    collision and timeout; ``<metric>_mean``, ``_mean_low``, ``_mean_high``, ``_iqm``,
    ``_iqm_low``, ``_iqm_high`` for cost, distance, bits (also ``success_*`` over the
    successful episodes only, ``nan`` if none), return, steps, senses and
    ``policy_seconds`` (compute per episode: planning or inference).

    Raises:
        ValueError: If there are no records.
    """
    if not records:
        raise ValueError("no episodes to summarise")
    out: dict[str, Any] = {"episodes": len(records)}
    for prefix, key in RATE_METRICS:
        x = np.array([float(bool(r[key])) for r in records])
        out[f"{prefix}_rate"] = float(np.mean(x))
        out[f"{prefix}_rate_low"], out[f"{prefix}_rate_high"] = bootstrap_ci(x)
    won = [r for r in records if r["success"]]
    for prefix, key, only_won in VALUE_METRICS:
        rows = won if only_won else records
        x = np.array([float(r[key]) for r in rows], dtype=np.float64)
        _describe(prefix, x, out, with_iqm=True)
    return {k: (_value(v) if isinstance(v, float) else v) for k, v in out.items()}


def _pairs(records: Sequence[Mapping[str, Any]],
           baseline: Sequence[Mapping[str, Any]]) -> list[tuple[Mapping[str, Any],
                                                               Mapping[str, Any]]]:
    by_seed = {int(r["seed"]): r for r in baseline}
    seeds = [int(r["seed"]) for r in records]
    missing = [s for s in seeds if s not in by_seed]
    if missing or len(set(seeds)) != len(seeds):
        raise ValueError(f"paired comparison needs the baseline on the same seeds "
                         f"(missing: {missing[:5]})")
    return [(r, by_seed[int(r["seed"])]) for r in records]


def _differences(pairs: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]],
                 key: str) -> np.ndarray:
    return np.array([float(a[key]) - float(b[key]) for a, b in pairs], dtype=np.float64)


def paired_differences(records: Sequence[Mapping[str, Any]],
                       baseline: Sequence[Mapping[str, Any]], key: str = "spc") -> np.ndarray:
    """Per-seed ``policy - baseline`` of one record key, in the records' order.

    Raises:
        ValueError: If the baseline lacks one of the records' seeds.
    """
    return _differences(_pairs(records, baseline), key)


def paired_comparison(
    records: Sequence[Mapping[str, Any]], baseline: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """Per-seed differences ``policy - baseline`` and the probability of improvement.

    ``<metric>_diff_mean`` with ``_diff_low``/``_diff_high`` (a bootstrap CI of the mean
    paired difference, resampling seeds) for success, cost, distance, bits and return;
    ``prob_improvement`` = ``P(return_policy > return_baseline)`` on paired seeds, ties
    counting one half, with ``prob_improvement_low``/``_high``. The return includes the
    collision and timeout penalties, so a crash never improves on a safe arrival.

    Raises:
        ValueError: If the baseline lacks one of the records' seeds.
    """
    pairs = _pairs(records, baseline)
    out: dict[str, Any] = {"paired_episodes": len(pairs)}
    for prefix, key in PAIRED_METRICS:
        d = _differences(pairs, key)
        out[f"{prefix}_diff_mean"] = float(np.mean(d)) if d.size else _NAN
        out[f"{prefix}_diff_low"], out[f"{prefix}_diff_high"] = bootstrap_ci(d)
    wins = np.array([1.0 if a["ret"] > b["ret"] else 0.5 if a["ret"] == b["ret"] else 0.0
                     for a, b in pairs])
    out["prob_improvement"] = float(np.mean(wins)) if wins.size else _NAN
    out["prob_improvement_low"], out["prob_improvement_high"] = bootstrap_ci(wins)
    return {k: (_value(v) if isinstance(v, float) else v) for k, v in out.items()}


def cost_ratio(
    records: Sequence[Mapping[str, Any]], baseline: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """Per-seed ``cost_policy / cost_baseline`` over the seeds where both succeeded."""
    pairs = [(a, b) for a, b in _pairs(records, baseline)
             if a["success"] and b["success"] and float(b["cost"]) > 0]
    ratio = np.array([float(a["cost"]) / float(b["cost"]) for a, b in pairs])
    out: dict[str, Any] = {"both_succeeded": len(pairs)}
    _describe("cost_ratio", ratio, out, with_iqm=True)
    return {k: (_value(v) if isinstance(v, float) else v) for k, v in out.items()}
