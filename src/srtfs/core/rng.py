"""Counter-based random streams: flight *i* draws the same numbers whatever batch it is flown in.

Each flight gets a 64-bit key from ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` — the
stream ``SeedSequence(seed).spawn(n)[i]`` would give it. A draw is then a pure function of
(key, stream, counter): a SplitMix64 finaliser (Steele, Lea & Flood 2014, "Fast splittable
pseudorandom number generators") over the key and a counter, so the numbers for step *n* of
flight *i* never depend on how many other flights share the arrays, on the chunking, on the
thread or on the worker that flies them. Uniforms are mapped to normals through the inverse
normal CDF (``ndtri``: Acklam's rational approximation polished by one Halley step on
``erfc``, relative error below 1e-15 over (0, 1)).

The scalar functions (``uniform``, ``normal``) are what the kernel calls per step; ``uniforms``
and ``normals`` are the same functions over arrays, for the once-per-flight dispersion draws.
"""

from __future__ import annotations

import math
import zlib

import numpy as np

from srtfs.core._jit import jit

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
M1 = np.uint64(0xBF58476D1CE4E5B9)
M2 = np.uint64(0x94D049BB133111EB)
STREAM_MULT = 0x2545F4914F6CDD1D
S30, S27, S31, S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
ONE = np.uint64(1)
INV_2_53 = 1.0 / 9007199254740992.0

# Stream numbers: one per purpose, so adding a consumer never shifts another's numbers.
STREAM_DISPERSION = 1
STREAM_NOISE = 2
STREAM_GUST = 3


def flight_keys(seed: int, flights: np.ndarray) -> np.ndarray:
    """64-bit keys, one per flight index, from ``SeedSequence(seed, spawn_key=(i,))``."""
    idx = np.asarray(flights, dtype=np.int64).ravel()
    out = np.empty(idx.shape, np.uint64)
    for j, i in enumerate(idx):  # set-up only, once per flight: never in the step loop
        out[j] = np.random.SeedSequence(int(seed), spawn_key=(int(i),)).generate_state(1, np.uint64)[0]
    return out


def stream_id(name: str) -> int:
    """A stable 32-bit number for a named sub-stream (e.g. a dispersed config path)."""
    return zlib.crc32(name.encode())


def stream_word(stream: int) -> np.uint64:
    """The 64-bit word a stream number is mixed in with (stream × a 64-bit odd constant)."""
    return np.uint64((int(stream) * STREAM_MULT) & 0xFFFFFFFFFFFFFFFF)


@jit(inline="always")
def mix64(z):
    """SplitMix64's finaliser (uint64 in, uint64 out; arithmetic wraps modulo 2^64)."""
    z = (z ^ (z >> S30)) * M1
    z = (z ^ (z >> S27)) * M2
    return z ^ (z >> S31)


@jit(inline="always")
def random_word(key, stream_word_, counter):
    """A uniform 64-bit word for (key, stream, counter): all three uint64."""
    z = mix64(key + GOLDEN * (counter + ONE))
    return mix64(z ^ stream_word_)


@jit(inline="always")
def uniform(key, stream_word_, counter):
    """A uniform number in the open interval (0, 1) with 53 random bits."""
    return (float(random_word(key, stream_word_, counter) >> S11) + 0.5) * INV_2_53


# Acklam's coefficients (P. J. Acklam, "An algorithm for computing the inverse normal
# cumulative distribution function", 2003; relative error 1.15e-9 before refinement).
_A = (-3.969683028665376e01, 2.209460984245205e02, -2.759285104469687e02,
      1.383577518672690e02, -3.066479806614716e01, 2.506628277459239e00)
_B = (-5.447609879822406e01, 1.615858368580409e02, -1.556989798598866e02,
      6.680131188771972e01, -1.328068155288572e01)
_C = (-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e00,
      -2.549732539343734e00, 4.374664141464968e00, 2.938163982698783e00)
_D = (7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e00, 3.754408661907416e00)
_SQRT_2PI = math.sqrt(2.0 * math.pi)


@jit(inline="always")
def ndtri(p):
    """Inverse of the standard normal CDF at p in (0, 1) (±inf at the ends, NaN outside)."""
    if not (p > 0.0 and p < 1.0):
        if p == 0.0:
            return -math.inf
        if p == 1.0:
            return math.inf
        return math.nan
    a, b, c, d = _A, _B, _C, _D
    if p < 0.02425:
        q = math.sqrt(-2.0 * math.log(p))
        x = ((((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5])
             / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0))
    elif p > 1.0 - 0.02425:
        q = math.sqrt(-2.0 * math.log(1.0 - p))
        x = -((((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5])
              / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0))
    else:
        q = p - 0.5
        r = q * q
        x = ((((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q
             / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0))
    # one Halley step on Phi(x) - p (Phi from erfc: accurate in both tails)
    if x < 0.0:
        e = 0.5 * math.erfc(-x / math.sqrt(2.0)) - p
    else:  # Phi(x) - p = (1 - p) - Q(x), without the cancellation near p = 1
        e = (1.0 - p) - 0.5 * math.erfc(x / math.sqrt(2.0))
    u = e * _SQRT_2PI * math.exp(0.5 * x * x)
    return x - u / (1.0 + 0.5 * x * u)


@jit(inline="always")
def normal(key, stream_word_, counter):
    """A standard normal number: ``ndtri`` of ``uniform``."""
    return ndtri(uniform(key, stream_word_, counter))


@jit
def _fill(keys, word, counters, out, gaussian):
    for i in range(out.size):
        u = uniform(keys[i], word, counters[i])
        out[i] = ndtri(u) if gaussian else u


def _draw(keys, stream: int, counter, gaussian: bool) -> np.ndarray:
    k, c = np.broadcast_arrays(np.asarray(keys, np.uint64), np.asarray(counter, np.uint64))
    out = np.empty(k.shape, np.float64)
    _fill(np.ascontiguousarray(k).ravel(), stream_word(stream), np.ascontiguousarray(c).ravel(),
          out.reshape(-1), gaussian)
    return out


def uniforms(keys: np.ndarray, stream: int, counter) -> np.ndarray:
    """``uniform`` over arrays: keys (N,) broadcast against counters."""
    return _draw(keys, stream, counter, False)


def normals(keys: np.ndarray, stream: int, counter) -> np.ndarray:
    """``normal`` over arrays (the inverse CDF of :func:`uniforms`)."""
    return _draw(keys, stream, counter, True)


_GUST_WORD = stream_word(STREAM_GUST)


@jit
def stream_word_gust():
    """The gust stream's word (``stream_word(STREAM_GUST)``)."""
    return _GUST_WORD
