"""Statistics over seeds for learning curves: smoothing, bootstrap bands, final performance, convergence.

The confidence intervals are percentile bootstraps over seeds (``scipy.stats.bootstrap``), with the
resampling drawn from a seeded generator so that a table is reproducible: one function,
:func:`bootstrap_ci`, for every statistic (the mean of :func:`bootstrap_mean_ci`, the IQM of
:func:`smc_marl.plotting.iqm_ci`). Only the convergence time of :func:`summarise` resamples seeds by
hand (its statistic is a trial count that can be NaN, not a vectorised reduction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "block_means", "bootstrap_ci", "bootstrap_mean_ci", "iqm", "final_performance", "convergence_trial", "summarise",
]


def _as_runs(returns):
    r = np.asarray(returns, dtype=np.float64)
    if r.ndim != 2 or r.shape[0] < 1 or r.shape[1] < 1:
        raise ValueError(f"returns must have shape (seeds, trials) with both >= 1, got {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError("returns must be finite")
    return r


def block_means(returns, window):
    """Smooth each run by averaging consecutive blocks of ``window`` trials.

    Parameters
    ----------
    returns : ndarray, shape (seeds, trials)
    window : int
        Trials per block, ``>= 1``; a last partial block is dropped.

    Returns
    -------
    x : ndarray, shape (blocks,)
        The trial at the centre of each block (1-based trial counts).
    smoothed : ndarray, shape (seeds, blocks)
    """
    r = _as_runs(returns)
    window = int(window)
    if window < 1 or window > r.shape[1]:
        raise ValueError(f"window must be in [1, {r.shape[1]}] (the number of trials), got {window}")
    blocks = r.shape[1] // window
    sm = r[:, : blocks * window].reshape(r.shape[0], blocks, window).mean(axis=2)
    x = (np.arange(blocks) + 0.5) * window
    return x, sm


def iqm(x, axis=-1):
    """Interquartile mean along ``axis`` (``scipy.stats.trim_mean`` with 25% cut at each end)."""
    from scipy.stats import trim_mean

    return trim_mean(x, 0.25, axis=axis)


#: the statistics :func:`bootstrap_ci` takes by name: each ``f(x, axis)``, vectorised over ``axis``
STATISTICS = {"mean": np.mean, "iqm": iqm}


def bootstrap_ci(samples, statistic="mean", confidence=0.95, n_resamples=2000, seed=0):
    """A statistic over the last axis and its percentile-bootstrap confidence interval.

    The one bootstrap of the library (:func:`bootstrap_mean_ci`, :func:`smc_marl.plotting.iqm_ci`):
    ``scipy.stats.bootstrap`` with ``method="percentile"`` and the resamples drawn from
    ``numpy.random.default_rng(seed)``, so that a table or a band is reproducible. Degenerate cases
    need no resampling: with fewer than two runs, or where the runs of a row are all equal, the
    interval is the point itself.

    Parameters
    ----------
    samples : array_like, shape (..., seeds)
        The last axis holds independent runs.
    statistic : {"mean", "iqm"} or callable
        A name of :data:`STATISTICS`, or a function ``f(x, axis)`` vectorised over ``axis``.
    confidence : float, default 0.95
    n_resamples : int, default 2000
    seed : int, default 0

    Returns
    -------
    point, low, high : ndarray, shape (...)
    """
    stat = STATISTICS[statistic] if isinstance(statistic, str) else statistic
    x = np.asarray(samples, dtype=np.float64)
    point = stat(x, axis=-1)
    if x.shape[-1] < 2:
        return point, point.copy(), point.copy()
    constant = np.ptp(x, axis=-1) == 0
    if np.all(constant):
        return point, point.copy(), point.copy()
    from scipy.stats import bootstrap

    res = bootstrap(
        (x,),
        stat,
        axis=-1,
        vectorized=True,
        confidence_level=confidence,
        n_resamples=n_resamples,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    low = np.where(constant, point, res.confidence_interval.low)
    high = np.where(constant, point, res.confidence_interval.high)
    return point, low, high


def bootstrap_mean_ci(samples, confidence=0.95, n_resamples=2000, seed=0):
    """Mean over the last axis and its percentile-bootstrap confidence interval (:func:`bootstrap_ci`).

    Parameters
    ----------
    samples : ndarray, shape (..., seeds)
        The last axis holds independent runs.

    Returns
    -------
    mean, low, high : ndarray, shape (...)
    """
    return bootstrap_ci(samples, "mean", confidence, n_resamples, seed)


def final_performance(returns, fraction=0.1):
    """Each run's mean return over its last ``fraction`` of trials, shape (seeds,)."""
    r = _as_runs(returns)
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    k = max(1, int(round(fraction * r.shape[1])))
    return r[:, -k:].mean(axis=1)


def convergence_trial(x, curve, final, level=0.95):
    """First trial from which a smoothed curve stays at ``level`` of its own improvement, or NaN.

    The threshold is ``curve[0] + level * (final - curve[0])``: 95% of the way from the first
    block's performance to the final performance (rewards can be negative, so "95% of the final
    performance" is read as 95% of the improvement). The curve has converged at the first block
    from which it never falls below the threshold again. A curve that never improves converges at
    its first block.

    A curve that declines is not converged: when its peak exceeds its final level by more than
    ``1 - level`` of the improvement up to the peak (``peak - final > (1 - level) (peak -
    curve[0])``), the result is NaN. (Counting the first crossing would credit the rise before the
    peak to a curve that then falls back.)

    Parameters
    ----------
    x : ndarray, shape (blocks,)
        Trial of each block.
    curve : ndarray, shape (blocks,)
        Smoothed mean return.
    final : float
        Final performance.
    """
    curve = np.asarray(curve, dtype=np.float64)
    start = curve[0]
    peak = curve.max()
    if peak - final > (1.0 - level) * (peak - start):
        return float("nan")
    if final <= start:
        return float(x[0])
    threshold = start + level * (final - start)
    below = np.flatnonzero(curve < threshold)
    if below.size == 0:
        return float(x[0])
    last = below[-1]
    return float(x[last + 1]) if last + 1 < len(x) else float(x[-1])


@dataclass
class Summary:
    """Final performance and convergence time of one configuration, with 95% bootstrap CIs."""

    final_mean: float
    final_low: float
    final_high: float
    convergence: float
    convergence_low: float
    convergence_high: float
    final_per_seed: np.ndarray
    #: the highest block of the seed-mean curve, and how far the final level is below it
    peak: float = float("nan")
    decline: float = float("nan")


def summarise(returns, window, fraction=0.1, level=0.95, n_resamples=1000, seed=0):
    """:class:`Summary` of runs of shape (seeds, trials).

    The convergence time is that of the seed-mean curve (smoothed over ``window`` trials); its CI
    is the percentile bootstrap over seeds of the same statistic.
    """
    r = _as_runs(returns)
    fin = final_performance(r, fraction)
    fm, flo, fhi = bootstrap_mean_ci(fin, n_resamples=n_resamples, seed=seed)
    x, sm = block_means(r, window)

    def conv(idx):
        c = sm[idx].mean(axis=0)
        return convergence_trial(x, c, fin[idx].mean(), level)

    point = conv(np.arange(r.shape[0]))
    rng = np.random.default_rng(seed)
    boots = np.array([conv(rng.integers(0, r.shape[0], r.shape[0])) for _ in range(n_resamples)])
    if np.isnan(point) or np.isnan(boots).mean() > 0.025:
        clo = chi = float("nan")  # declines in more than 2.5% of the resamples: no CI of a trial count
    else:
        clo, chi = np.nanquantile(boots, [0.025, 0.975])
    peak = float(sm.mean(axis=0).max())
    return Summary(float(fm), float(flo), float(fhi), point, float(clo), float(chi), fin, peak, peak - float(fm))
