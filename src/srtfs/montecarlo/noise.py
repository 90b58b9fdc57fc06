"""The config's per-step noise as engine noise terms (knob name, process, scale)."""

from __future__ import annotations

from srtfs.config import Config
from srtfs.core.engine import NoiseTerm

KNOB_OF_PATH = {
    "motor.thrust_scale": "thrust_scale",
    "rocket.aerodynamics.cd_scale": "cd_scale",
    "rocket.aerodynamics.cn_scale": "cn_scale",
    "atmosphere.density_scale": "density_scale",
    "atmosphere.temperature_offset": "temperature_offset_k",
    "wind.speed": "wind_speed_mps",
    "wind.direction": "wind_direction_deg",
}


def noise_terms(cfg: Config) -> tuple[NoiseTerm, ...]:
    terms = []
    for path, spec in sorted(cfg.uncertainty.noise.items()):
        scale = spec.half_width if spec.process == "uniform" else spec.sigma
        terms.append(NoiseTerm(KNOB_OF_PATH[path], spec.process, float(scale)))
    return tuple(terms)
