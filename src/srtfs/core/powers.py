"""x ** n near a power already computed: the step loop's shortcut through ``math.pow``.

The five stages of a step and the next step's first stage evaluate the pressure ratio
(T / T_b) ** (-g0 / (R L)) and the power-law wind (z / z_ref) ** alpha at bases that differ by
a few parts in 10^5. ``power`` remembers the last power it computed with ``math.pow`` (``MEMO``
floats of the flight's scratch: base, its reciprocal, exponent, result) and takes a base within
``NEAR`` of that one from x ** n = m (1 + e) ** n = m exp(n log(1 + e)), both series to the
fifth order: with |e| < 5e-4 and |n e| < 2.5e-3 the truncation is below 1e-18 of the result, under
the rounding of ``math.pow`` itself. An empty memo (the array APIs) always calls ``math.pow``.
"""

from __future__ import annotations

import math

from srtfs.core._jit import jit

MEMO = 4  # base, 1 / base, exponent, power
NEAR = 5e-4  # |x / base - 1| taken from the series
NEAR_LOG = 2.5e-3  # |n (x / base - 1)| taken from the series
# the series' coefficients 1/3, 1/6, 1/24, 1/120 as products (a division by a constant is not
# turned into a product under strict IEEE arithmetic, and would lie on the step's chain)
THIRD, SIXTH, TWENTY_FOURTH, HUNDRED_TWENTIETH = 1.0 / 3.0, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0


@jit(inline="always")
def power(x, n, memo):
    """x ** n for x > 0, through ``memo`` (see the module); memo of size 0: ``math.pow``."""
    if memo.shape[0] == MEMO and n == memo[2]:
        e = (x - memo[0]) * memo[1]
        if abs(e) < NEAR and abs(n * e) < NEAR_LOG:  # both series in Estrin's form (short chains)
            e2 = e * e
            lg = n * e * ((1.0 - 0.5 * e) + e2 * ((THIRD - 0.25 * e) + 0.2 * e2))  # n log(1 + e)
            l2 = lg * lg
            return memo[3] * ((1.0 + lg) + l2 * ((0.5 + lg * SIXTH) + l2 * (TWENTY_FOURTH + lg * HUNDRED_TWENTIETH)))
    value = math.pow(x, n)
    if memo.shape[0] == MEMO:
        memo[0], memo[1], memo[2], memo[3] = x, 1.0 / x, n, value
    return value
