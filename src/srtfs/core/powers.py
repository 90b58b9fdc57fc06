"""x ** n near a power already computed: the step loop's shortcut through ``math.pow``.

The five stages of a step and the next step's first stage evaluate the pressure ratio
(T / T_b) ** (-g0 / (R L)) and the power-law wind (z / z_ref) ** alpha at bases that differ by
a few parts in 10^5. ``power`` remembers the last power it computed with ``math.pow`` (``MEMO``
floats of the flight's scratch: base, its reciprocal, exponent, result, and the binomial
coefficients C(n, 2) … C(n, 6) of that exponent) and takes a base within ``NEAR`` of that one
from the binomial series x ** n = m (1 + e) ** n = m Σ_k C(n, k) e^k to the sixth order. With
|e| < 5e-4 and |n e| < 2.5e-3 the first term left out, |C(n, 7) e^7| ≤ (|n e| + 6 |e|)^7 / 7!, is
below 4e-20 of the result, far under the rounding of ``math.pow`` itself. The polynomial is
summed in Estrin's form (three short chains joined by e² and e⁴), so it lies on the step's chain
for about as long as two multiplications and adds per pair. An empty memo (the array APIs)
always calls ``math.pow``.
"""

from __future__ import annotations

import math

from srtfs.core._jit import jit

MEMO = 9  # base, 1 / base, exponent, power, C(n, 2) .. C(n, 6)
NEAR = 5e-4  # |x / base - 1| taken from the series
NEAR_LOG = 2.5e-3  # |n (x / base - 1)| taken from the series


@jit(inline="always")
def power(x, n, memo):
    """x ** n for x > 0, through ``memo`` (see the module); memo of size 0: ``math.pow``."""
    if memo.shape[0] == MEMO and n == memo[2]:
        e = (x - memo[0]) * memo[1]
        if abs(e) < NEAR and abs(n * e) < NEAR_LOG:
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
        memo[0], memo[1], memo[2], memo[3] = x, 1.0 / x, n, value
    return value
