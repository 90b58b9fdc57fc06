"""x ** n near a power already computed: the step loop's shortcut through ``math.pow``.

The five stages of a step and the next step's first stage evaluate the pressure ratio
(T / T_b) ** (-g0 / (R L)) and the power-law wind (z / z_ref) ** alpha at bases that differ by
a few parts in 10^5 to 10^3. ``power`` remembers the last power it computed with ``math.pow``
(``MEMO`` floats of the flight's scratch: base, its reciprocal, exponent, result, the binomial
coefficients C(n, 2) … C(n, 6) of that exponent and its window) and takes a base within the
window of that one from the binomial series x ** n = m (1 + e) ** n = m Σ_k C(n, k) e^k to the
sixth order. The window is where the first term left out is below ``TRUNCATION`` of the result:
|C(n, 7)| |e|^7 < 1e-18 (the later terms shrink by (|n| + 7) |e| / 8 each), at most ``NEAR_MAX``
— 5.4e-3 for the troposphere's exponent 5.26, 2.4e-4 for the 20–32 km layer's −34.2, 4.9e-3
for a 1/7 wind law — far under the rounding of ``math.pow`` itself. The polynomial is summed in
Estrin's form (short chains joined by e²). An empty memo (the array APIs) always calls
``math.pow``.
"""

from __future__ import annotations

import math

from srtfs.core._jit import jit

MEMO = 10  # base, 1 / base, exponent, power, C(n, 2) .. C(n, 6), window
TRUNCATION = 1e-18  # the first left-out term's bound, relative to the power
NEAR_MAX = 1e-2  # the widest window (|x / base - 1|)


@jit(inline="always")
def window(n, c6):
    """The widest |e| where |C(n, 7) e^7| < ``TRUNCATION`` (``NEAR_MAX`` for an exponent 0..6,
    whose series ends), from C(n, 6)."""
    c7 = abs(c6 * (n - 6.0) / 7.0)
    return NEAR_MAX if c7 == 0.0 else min(NEAR_MAX, math.pow(TRUNCATION / c7, 1.0 / 7.0))


@jit(inline="always")
def power(x, n, memo):
    """x ** n for x > 0, through ``memo`` (see the module); memo of size 0: ``math.pow``."""
    if memo.shape[0] == MEMO and n == memo[2]:
        e = (x - memo[0]) * memo[1]
        if abs(e) < memo[9]:
            e2 = e * e
            q = (n + memo[4] * e) + e2 * ((memo[5] + memo[6] * e) + e2 * (memo[7] + memo[8] * e))
            return memo[3] * (1.0 + e * q)
    value = math.pow(x, n)
    if memo.shape[0] == MEMO:
        if n != memo[2]:  # a new exponent: its binomial coefficients C(n, k) = C(n, k-1) (n - k + 1) / k
            c = n
            for k in range(2, 7):
                c = c * (n - (k - 1)) / k
                memo[2 + k] = c
            memo[9] = window(n, c)
        memo[0], memo[1], memo[2], memo[3] = x, 1.0 / x, n, value
    return value
