"""``exp`` written in plain float64 arithmetic, for the compiled inner loops.

Every agent's Boltzmann weights (:mod:`smc_marl.kernels`) are a loop of exponentials; with 40
actions they were most of the cost of a SARSA step. The platform's ``exp`` is a call into its math
library, which no compiler vectorises; :func:`exp` here is ordinary numba code compiled with
``inline="always"``, so that such a loop runs four (or eight) exponentials at a time. It is about
2.3x faster per exponential in a loop (``python benchmarks/bench_exp.py``). Its results depend
only on IEEE-754 additions, multiplications and roundings, not on which ``libm`` the machine has,
so the agents' numbers are the same on every platform.

Accuracy, checked against numpy's ``exp`` in ``tests/test_elementary.py``: within one unit in the
last place (ulp) on all of float64 (exactly equal for about 88% of arguments), 0 below ``-745.2``,
inf above ``709.79``, NaN for NaN.

Method
------
The textbook construction: ``x = k ln 2 + r`` with ``k`` the nearest integer to ``x / ln 2``, the
product ``k ln 2`` taken in two parts whose leading part has trailing zero bits, so that ``k`` times
it is exact (Cody and Waite 1980); a Taylor polynomial of ``exp(r)`` on ``|r| <= ln(2) / 2`` with
enough terms that its truncation error is below ``2**-57`` relative, in Horner form; a scaling by
``2**k`` as two exact powers of two, so that a subnormal result is rounded once. The coefficients
are ``1 / n!``, computed below.

We tried the same for ``sin`` and ``cos`` (the boat's dynamics): an inlined Taylor ``sincos`` was
slower than the platform's two calls, whose short latency matters more in the boat's sequential
sub-steps, so the boat keeps ``math.sin`` and ``math.cos``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["exp"]


@intrinsic
def _bits_as_float64(typingctx, bits):
    """The float64 whose IEEE-754 bit pattern is the int64 ``bits`` (a no-op for the machine)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return sig, codegen


def _inverse_factorial(n):
    return 1.0 / math.factorial(n)


# x = k ln2 + r, |r| <= ln2 / 2; Taylor to r^13 (truncation < 0.35^14 / 14! = 4e-18 < 2**-57).
_LOG2E = 1.0 / math.log(2.0)
_LN2_HI = 6.93147180369123816490e-01  # ln 2 to 32 bits (trailing zeros: k * _LN2_HI is exact)
_LN2_LO = 1.90821492927058770002e-10  # ln 2 - _LN2_HI
_E2, _E3, _E4, _E5, _E6, _E7, _E8, _E9, _E10, _E11, _E12, _E13 = (_inverse_factorial(n) for n in range(2, 14))
_EXP_MIN = -746.0  # exp(-746) rounds to 0
_EXP_MAX = 710.0  # exp(710) overflows


@njit(cache=True, inline="always")
def exp(x):
    """``e**x`` for a float64 ``x``, within one ulp (see the module's Notes); vectorisable.

    Parameters
    ----------
    x : float

    Returns
    -------
    float
        ``exp(x)``; ``0.0`` for ``x <= -745.2``, ``inf`` for ``x >= 709.79``, NaN for NaN.
    """
    xc = min(max(x, _EXP_MIN), _EXP_MAX)
    k = math.floor(xc * _LOG2E + 0.5)
    r = (xc - k * _LN2_HI) - k * _LN2_LO
    p = _E13
    p = p * r + _E12
    p = p * r + _E11
    p = p * r + _E10
    p = p * r + _E9
    p = p * r + _E8
    p = p * r + _E7
    p = p * r + _E6
    p = p * r + _E5
    p = p * r + _E4
    p = p * r + _E3
    p = p * r + _E2
    p = p * r + 1.0
    p = p * r + 1.0
    # 2**k as two exact powers of two (each a normal number for |k| <= 1076), so that a result in
    # the subnormal range is rounded once, by the last multiplication.
    ki = np.int64(k)
    k1 = ki >> 1
    k2 = ki - k1
    result = p * _bits_as_float64((k1 + 1023) << 52) * _bits_as_float64((k2 + 1023) << 52)
    if x != x:
        return x
    return result
