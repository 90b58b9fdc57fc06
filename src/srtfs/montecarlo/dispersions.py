"""Per-flight values of the dispersed config keys, by inverse CDF of each flight's own uniforms.

Flight *i* draws uniform u from its key (``srtfs.core.rng``) on a sub-stream named after the
dotted path, so its values never depend on the batch, the chunking, the worker count, or on
which other keys are dispersed. A chunk of a Sobol design (``montecarlo/design.py``) carries
its rows on the config instead, and its flights fly those.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr, ndtri

from srtfs.config import Config, get_path
from srtfs.core import rng


def _uniforms(keys: np.ndarray, path: str) -> np.ndarray:
    return rng.uniforms(keys, rng.STREAM_DISPERSION * 0x100000000 + rng.stream_id(path), 0)


def draw(dist, nominal: float, u: np.ndarray) -> np.ndarray:
    """Values of one dispersion (a resolved ``srtfs.config.Dispersion``) at uniforms u."""
    kind = dist.distribution
    mean = nominal if dist.mean is None else dist.mean
    if kind == "normal":
        return mean + dist.sigma * ndtri(u)
    if kind == "choice":
        values = np.asarray(dist.values, float)
        return values[np.minimum((u * values.size).astype(np.int64), values.size - 1)]
    if kind == "truncated_normal":
        lo, hi = ndtr((dist.low - mean) / dist.sigma), ndtr((dist.high - mean) / dist.sigma)
        return np.clip(mean + dist.sigma * ndtri(lo + u * (hi - lo)), dist.low, dist.high)
    if dist.low is not None and dist.high is not None:
        low, high = dist.low, dist.high
    else:
        low, high = mean - dist.half_width, mean + dist.half_width
    if kind == "uniform":
        return low + (high - low) * u
    mode = mean if dist.mode is None else dist.mode  # triangular
    width = high - low
    cut = (mode - low) / width
    left = low + np.sqrt(u * width * (mode - low))
    right = high - np.sqrt((1.0 - u) * width * (high - mode))
    return np.where(u < cut, left, right)


def sample(cfg: Config, keys: np.ndarray) -> dict[str, np.ndarray]:
    """{dotted path: (N,) values} for every dispersed key of the config, for flights ``keys``."""
    rows = cfg.uncertainty._design_values
    if rows is not None:  # a Sobol design's rows for this chunk, in flight order
        return {path: np.asarray(rows[path], float)[: np.size(keys)] for path in sorted(rows)}
    out = {}
    for path, dist in sorted(cfg.uncertainty.dispersions.items()):
        out[path] = draw(dist, get_path(cfg, path), _uniforms(keys, path))
    return out
