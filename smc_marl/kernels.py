"""The numerical kernels of SMC-learning and its baselines, as small pure functions.

Every function here is compiled with numba and takes its randomness as explicit uniform numbers
``u`` in ``[0, 1)``, drawn by the caller from a seeded ``numpy.random.Generator``. The agents in
:mod:`smc_marl.agents` and the compiled engine call these same functions, so the two paths cannot
drift apart. Names follow Lazaric, Restelli and Bonarini, "Reinforcement Learning in Continuous
Action Spaces through Sequential Monte Carlo Methods", NIPS 2007 (below: "the paper").

=============================  ==========================================
paper                          function
=============================  ==========================================
Eq. 1, SARSA target            :func:`sarsa_target`, :func:`td_update`
Eq. 2, importance weights      :func:`importance_weight_update`
Boltzmann distribution         :func:`boltzmann_weights`, :func:`boltzmann_exponentials`
Eq. 3, effective sample size   :func:`effective_sample_size`
Sec. 3.3, systematic resample  :func:`systematic_resample`
Eq. 5-6, uniform kernels       :func:`uniform_kernel_bounds`, :func:`kernel_move`
Sec. 3.1, action selection     :func:`select_by_weight`
=============================  ==========================================

The functions are compiled with ``inline="always"``: numba copies their code into the compiled
function that calls them (an agent's step function, or another kernel), so that one step of an
agent is one compiled function. A call would cost more than these small functions do: for a callee
that may raise, numba also updates the reference count of every array involved (an atomic operation
each way). Called from Python they are ordinary compiled functions; the arithmetic is the same.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .elementary import exp

__all__ = [
    "sarsa_target",
    "td_update",
    "boltzmann_exponentials",
    "boltzmann_weights",
    "importance_weight_update",
    "effective_sample_size",
    "cumulative_weights",
    "select_by_weight",
    "systematic_resample",
    "uniform_kernel_bounds",
    "kernel_move",
    "sort_samples",
]


@njit(cache=True, inline="always")
def sarsa_target(reward, gamma, next_value, terminal):
    """The target utility ``u(r_t, a_{t+1}, s_{t+1}) = r_t + gamma Q(s_{t+1}, a_{t+1})`` of Eq. 1.

    A terminal transition has no successor: its target is ``r_t``.
    """
    if terminal:
        return reward
    return reward + gamma * next_value


@njit(cache=True, inline="always")
def td_update(value, target, alpha):
    """Eq. 1: ``Q <- (1 - alpha) Q + alpha u``; returns the new value."""
    return (1.0 - alpha) * value + alpha * target


@njit(cache=True, inline="always")
def _maximum(q):
    """The largest element of ``q`` (shape ``(N,)``, ``N >= 1``, no NaN), in four running maxima.

    The maximum is the same in any order; four independent comparisons per round keep the
    processor busy where one running maximum would wait for each comparison in turn.
    """
    n = q.shape[0]
    m0 = m1 = m2 = m3 = q[0]
    i = 1
    while i + 3 < n:
        if q[i] > m0:
            m0 = q[i]
        if q[i + 1] > m1:
            m1 = q[i + 1]
        if q[i + 2] > m2:
            m2 = q[i + 2]
        if q[i + 3] > m3:
            m3 = q[i + 3]
        i += 4
    while i < n:
        if q[i] > m0:
            m0 = q[i]
        i += 1
    return max(max(m0, m1), max(m2, m3))


@njit(cache=True, inline="always")
def boltzmann_exponentials(q, tau, out):
    """Unnormalised Boltzmann weights ``e_i = exp((q_i - max_j q_j) / tau)``, each in ``[0, 1]``.

    Parameters
    ----------
    q : ndarray of float64, shape (N,)
        Action values.
    tau : float
        Temperature, ``tau > 0``.
    out : ndarray of float64, shape (N,)
        Written with the ``e_i`` (may not alias ``q``).

    Notes
    -----
    Subtracting the maximum keeps every exponent ``<= 0``, so the result is finite for any finite
    ``q`` and any ``tau > 0``, and the largest weight is exactly 1. The exponents are computed as
    ``(q_i - max q) * (1 / tau)`` and the exponentials with :func:`smc_marl.elementary.exp`, in a
    loop of their own that the compiler vectorises.
    """
    n = q.shape[0]
    m = _maximum(q)
    inv_tau = 1.0 / tau
    for i in range(n):
        out[i] = exp((q[i] - m) * inv_tau)
    return out


@njit(cache=True, inline="always")
def boltzmann_weights(q, tau, out):
    """Normalised Boltzmann (softmax) weights ``w_i = exp(q_i / tau) / sum_j exp(q_j / tau)``.

    Parameters
    ----------
    q : ndarray of float64, shape (N,)
        Action values.
    tau : float
        Temperature, ``tau > 0``.
    out : ndarray of float64, shape (N,)
        Written with the weights (may not alias ``q``).

    Notes
    -----
    :func:`boltzmann_exponentials` divided by their sum (in index order).
    """
    boltzmann_exponentials(q, tau, out)
    total = 0.0
    for i in range(q.shape[0]):
        total += out[i]
    for i in range(q.shape[0]):
        out[i] /= total
    return out


@njit(cache=True, inline="always")
def importance_weight_update(weights, delta_q, tau):
    """Eq. 2 of the paper, in place: ``w_i <- w_i exp(dQ_i / tau) / sum_j w_j exp(dQ_j / tau)``.

    Parameters
    ----------
    weights : ndarray of float64, shape (N,)
        Normalised weights ``w^t``; overwritten with ``w^{t+1}``.
    delta_q : ndarray of float64, shape (N,)
        ``Q^{t+1}(s, a_i) - Q^t(s, a_i)``.
    tau : float
        Temperature, ``tau > 0``.

    Notes
    -----
    Computed in log space (the largest exponent subtracted) so that a large ``dQ / tau`` cannot
    overflow. A weight that underflows to zero stays zero: that sample is lost to the next
    resampling, as in any particle filter.
    """
    n = weights.shape[0]
    m = -np.inf
    for i in range(n):
        if weights[i] > 0.0:
            e = delta_q[i] / tau
            if e > m:
                m = e
    total = 0.0
    for i in range(n):
        if weights[i] > 0.0:
            weights[i] = weights[i] * exp(delta_q[i] / tau - m)
        total += weights[i]
    for i in range(n):
        weights[i] /= total
    return weights


@njit(cache=True, inline="always")
def effective_sample_size(weights):
    """Eq. 3: ``N_eff = 1 / sum_i w_i^2`` of normalised weights, a number in ``[1, N]``."""
    s = 0.0
    for i in range(weights.shape[0]):
        s += weights[i] * weights[i]
    return 1.0 / s


@njit(cache=True, inline="always")
def cumulative_weights(weights, out):
    """Running sums ``c_i = w_1 + ... + w_i`` (``out`` of the same shape), for :func:`select_by_weight`."""
    c = 0.0
    for i in range(weights.shape[0]):
        c += weights[i]
        out[i] = c
    return out


# Up to this many weights, select_by_weight counts instead of searching (the same index, see there).
_COUNT_SELECT_MAX = 64


@njit(cache=True, inline="always")
def select_by_weight(cum_weights, u):
    """Section 3.1: draw index ``i`` with probability ``w_i``, in O(log N).

    Parameters
    ----------
    cum_weights : ndarray of float64, shape (N,)
        Cumulative weights (:func:`cumulative_weights`); they need not end exactly at 1.
    u : float
        A uniform number in ``[0, 1)``.

    Returns
    -------
    int
        The smallest ``i`` with ``c_i > u c_N`` (``N - 1`` if rounding leaves none), never an index
        of zero weight.

    Notes
    -----
    For ``N > 64`` a binary search (``O(log N)``, the paper's complexity). For smaller ``N`` the
    index is the number of ``c_j <= u c_N`` (clipped to ``N - 1``): since the ``c_j`` never
    decrease, that is the same index, and a count, which the compiler vectorises and which has no
    branch to mispredict, is faster at these sizes than the search.
    """
    n = cum_weights.shape[0]
    target = u * cum_weights[n - 1]
    if n <= _COUNT_SELECT_MAX:
        count = 0
        for j in range(n):
            count += cum_weights[j] <= target
        return min(count, n - 1)
    lo = 0
    hi = n - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if cum_weights[mid] > target:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True, inline="always")
def systematic_resample(cum_weights, u, parents):
    """Systematic resampling (Arulampalam et al. 2002, the paper's ref. [1]) in O(N).

    Parameters
    ----------
    cum_weights : ndarray of float64, shape (N,)
        Cumulative normalised weights.
    u : float
        One uniform number in ``[0, 1)``: the offset of the comb ``(u + k) / N``, ``k = 0..N-1``.
    parents : ndarray of int64, shape (N,)
        Written with the parent index of each child, in increasing order.

    Notes
    -----
    Sample ``i`` is copied ``floor(N w_i)`` or ``ceil(N w_i)`` times: the comb's teeth are
    ``1 / N`` apart, so an interval of length ``w_i`` holds either of those counts.
    """
    n = cum_weights.shape[0]
    total = cum_weights[n - 1]
    i = 0
    for k in range(n):
        pos = (u + k) / n * total
        while i < n - 1 and cum_weights[i] <= pos:
            i += 1
        parents[k] = i
    return parents


@njit(cache=True, inline="always")
def uniform_kernel_bounds(samples, low, high, left, right):
    """Eq. 6: the support ``[left_i, right_i]`` of each sample's uniform kernel, inside the bounds.

    Parameters
    ----------
    samples : ndarray of float64, shape (N,)
        Sample actions sorted in increasing order, ``N >= 2``.
    low, high : float
        Action bounds.
    left, right : ndarray of float64, shape (N,)
        Written with the kernel supports (absolute positions, not offsets).

    Notes
    -----
    The paper's kernels, as offsets from ``a_i``:

    * interior: ``K_i = U[(a_{i-1} - a_i) / 2, (a_{i+1} - a_i) / 2]``, from the midpoint with the
      left neighbour to the midpoint with the right one;
    * first: ``K_1 = U[a_1 - a_2, (a_2 - a_1) / 2]``; last: ``K_N = U[(a_{N-1} - a_N) / 2, a_N - a_{N-1}]``,
      reaching a whole gap outwards so the samples can spread to the whole domain.

    The supports do not overlap. Each is then intersected with ``[low, high]`` (the kernel is
    truncated, not clipped, so no probability piles up on the bounds).
    """
    n = samples.shape[0]
    for i in range(n):
        if i == 0:
            lft = samples[0] - (samples[1] - samples[0])
        else:
            lft = 0.5 * (samples[i - 1] + samples[i])
        if i == n - 1:
            rgt = samples[n - 1] + (samples[n - 1] - samples[n - 2])
        else:
            rgt = 0.5 * (samples[i] + samples[i + 1])
        left[i] = min(max(lft, low), high)
        right[i] = min(max(rgt, low), high)
    return left, right


@njit(cache=True, inline="always")
def kernel_move(left, right, u):
    """Eq. 5 with the uniform kernel: a new action drawn uniformly on ``[left, right]`` with ``u``."""
    return left + u * (right - left)


@njit(cache=True, inline="always")
def sort_samples(actions, values, weights):
    """Sort a state's samples by action, carrying their values and weights (insertion sort, in place).

    Keeping the samples sorted makes a sample's neighbours in Eq. 6 its neighbours in the array.
    """
    n = actions.shape[0]
    for i in range(1, n):
        a = actions[i]
        v = values[i]
        w = weights[i]
        j = i - 1
        while j >= 0 and actions[j] > a:
            actions[j + 1] = actions[j]
            values[j + 1] = values[j]
            weights[j + 1] = weights[j]
            j -= 1
        actions[j + 1] = a
        values[j + 1] = v
        weights[j + 1] = w
