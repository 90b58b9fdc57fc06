"""The names of a flight's random sources that have no per-flight value (a Sobol design's
stream columns, ``design.py``; the inputs ``srtfs sensitivity`` lists for them): each per-step
noise term, ``noise.<config path>``, and the gust series, ``gusts``. Names only, so that the
analysis reads them without importing the flight engine."""

from __future__ import annotations

NOISE_PREFIX = "noise."
GUSTS = "gusts"
NOISE_INPUT = "noise"  # the single column of every random source, in stores of earlier versions


def is_source(name: str) -> bool:
    """Whether a design column is a random source (a stream, no value): a noise term or the gusts."""
    return name == GUSTS or name.startswith(NOISE_PREFIX)
