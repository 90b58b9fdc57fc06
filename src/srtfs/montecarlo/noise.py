"""The config's per-step noise as engine noise terms (knob name, process, scale)."""

from __future__ import annotations

from srtfs.config import Config
from srtfs.core.engine import NoiseTerm
from srtfs.core.records import NOISE_PATHS

KNOB_OF_PATH = NOISE_PATHS


def noise_terms(cfg: Config) -> tuple[NoiseTerm, ...]:
    terms = []
    for path, spec in sorted(cfg.uncertainty.noise.items()):
        scale = spec.half_width if spec.process == "uniform" else spec.sigma
        terms.append(NoiseTerm(KNOB_OF_PATH[path], spec.process, float(scale)))
    return tuple(terms)
