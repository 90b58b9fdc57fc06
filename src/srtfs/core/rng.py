"""Counter-based random streams: flight *i* draws the same numbers whatever batch it is flown in.

Each flight gets a 64-bit key from ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` — the
stream ``SeedSequence(seed).spawn(n)[i]`` would give it. A draw is then a pure function of
(key, stream, counter): a SplitMix64 finaliser (Steele, Lea & Flood 2014, "Fast splittable
pseudorandom number generators") over the key and a counter, so the numbers for step *n* of
flight *i* never depend on how many other flights share the arrays, on the chunking, on the
thread or on the worker that flies them. Uniforms are mapped to normals through the inverse
normal CDF (``ndtri``: Wichura's AS 241, relative error about 1e-16 over (0, 1), no logarithm
in the central 85 %).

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


# Wichura's AS 241 (PPND16), "The percentage points of the normal distribution", Applied
# Statistics 37 (1988) 477-484: relative error about 1e-16; the central 85 % of (0, 1) is one
# rational function (no logarithm). The coefficients as in CPython's statistics.NormalDist.
_A = (3.3871328727963666080e0, 1.3314166789178437745e2, 1.9715909503065514427e3,
      1.3731693765509461125e4, 4.5921953931549871457e4, 6.7265770927008700853e4,
      3.3430575583588128105e4, 2.5090809287301226727e3)
_B = (1.0, 4.2313330701600911252e1, 6.8718700749205790830e2, 5.3941960214247511077e3,
      2.1213794301586595867e4, 3.9307895800092710610e4, 2.8729085735721942674e4,
      5.2264952788528545610e3)
_C = (1.42343711074968357734e0, 4.63033784615654529590e0, 5.76949722146069140550e0,
      3.64784832476320460504e0, 1.27045825245236838258e0, 2.41780725177450611770e-1,
      2.27238449892691845833e-2, 7.74545014278341407640e-4)
_D = (1.0, 2.05319162663775882187e0, 1.67638483018380384940e0, 6.89767334985100004550e-1,
      1.48103976427480074590e-1, 1.51986665636164571966e-2, 5.47593808499534494600e-4,
      1.05075007164441684324e-9)
_E = (6.65790464350110377720e0, 5.46378491116411436990e0, 1.78482653991729133580e0,
      2.96560571828504891230e-1, 2.65321895265761230930e-2, 1.24266094738807843860e-3,
      2.71155556874348757815e-5, 2.01033439929228813265e-7)
_F = (1.0, 5.99832206555887937690e-1, 1.36929880922735805310e-1, 1.48753612908506148525e-2,
      7.86869131145613259100e-4, 1.84631831751005468180e-5, 1.42151175831644588870e-7,
      2.04426310338993978564e-15)


@jit(inline="always")
def _poly7(c, x):
    """c[0] + c[1] x + ... + c[7] x^7 (Horner)."""
    return ((((((c[7] * x + c[6]) * x + c[5]) * x + c[4]) * x + c[3]) * x + c[2]) * x + c[1]) * x + c[0]


@jit(inline="always")
def ndtri(p):
    """Inverse of the standard normal CDF at p in (0, 1) (±inf at the ends, NaN outside)."""
    if not (p > 0.0 and p < 1.0):
        if p == 0.0:
            return -math.inf
        if p == 1.0:
            return math.inf
        return math.nan
    q = p - 0.5
    if abs(q) <= 0.425:
        r = 0.180625 - q * q
        return q * _poly7(_A, r) / _poly7(_B, r)
    r = math.sqrt(-math.log(p if q < 0.0 else 1.0 - p))
    if r <= 5.0:
        x = _poly7(_C, r - 1.6) / _poly7(_D, r - 1.6)
    else:
        x = _poly7(_E, r - 5.0) / _poly7(_F, r - 5.0)
    return -x if q < 0.0 else x


@jit(step=True)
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
    # copies (np.array): a one-element broadcast view is read-only, a numba type of its own
    with np.errstate(over="ignore"):  # (plain Python, NUMBA_DISABLE_JIT: the uint64 words wrap)
        _fill(np.array(k, order="C").ravel(), stream_word(stream), np.array(c, order="C").ravel(),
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
