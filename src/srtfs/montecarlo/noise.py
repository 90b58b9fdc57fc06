"""The config's per-step noise as engine noise terms (knob name, process, scale), and the
names of a flight's random sources that have no per-flight value: each noise term
(``noise.<config path>``) and the gust series (``gusts``). A Sobol design gives each of them
its own column (``montecarlo.design``): the column's rows fly another row's stream for that
source alone."""

from __future__ import annotations

import numpy as np

from srtfs.config import Config
from srtfs.core import rng
from srtfs.core.engine import NoiseTerm
from srtfs.core.records import NOISE_PATHS
from srtfs.montecarlo.sources import GUSTS, NOISE_PREFIX

KNOB_OF_PATH = NOISE_PATHS


def noise_terms(cfg: Config) -> tuple[NoiseTerm, ...]:
    """The engine's noise terms, in the order of the config paths (as :func:`noise_sources`)."""
    terms = []
    for path, spec in sorted(cfg.uncertainty.noise.items()):
        scale = spec.half_width if spec.process == "uniform" else spec.sigma
        terms.append(NoiseTerm(KNOB_OF_PATH[path], spec.process, float(scale)))
    return tuple(terms)


def noise_sources(cfg: Config) -> list[str]:
    """``noise.<path>`` of each noise term, in :func:`noise_terms`' order."""
    return [NOISE_PREFIX + path for path in sorted(cfg.uncertainty.noise)]


def has_gusts(cfg: Config) -> bool:
    """Whether a flight may fly a gust series: a turbulence intensity above 0, dispersed, or on
    a wind level."""
    wind = cfg.wind
    if (wind.turbulence_intensity or 0.0) > 0.0 or "wind.turbulence_intensity" in cfg.uncertainty.dispersions:
        return True
    levels = wind.levels_data  # multi-level wind: each level its own intensity (``flight.build_vehicle``)
    if levels is None or levels.turbulence_intensity is None:
        return False
    return bool(np.any(np.nan_to_num(np.asarray(levels.turbulence_intensity, float)) > 0.0))


def random_sources(cfg: Config) -> list[str]:
    """The flight's random sources without a per-flight value: noise terms, then the gusts."""
    return noise_sources(cfg) + ([GUSTS] if has_gusts(cfg) else [])


def source_keys(cfg: Config, seed: int, keys: np.ndarray, other: tuple[tuple[str, int], ...]):
    """(noise_keys (N, terms) or None, gust_keys (N,) or None) for ``engine.fly``: each source
    named in ``other`` draws from the keys of the flights that start at its index there."""
    noise_keys = gust_keys = None
    names = noise_sources(cfg)
    for source, first in other:
        theirs = rng.flight_keys(seed, np.arange(first, first + np.size(keys), dtype=np.int64))
        if source == GUSTS:
            gust_keys = theirs
        else:
            if noise_keys is None:
                noise_keys = np.repeat(np.asarray(keys, np.uint64)[:, None], len(names), axis=1)
            noise_keys[:, names.index(source)] = theirs
    return noise_keys, gust_keys
