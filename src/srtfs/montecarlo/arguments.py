"""The Python API's arguments (``srtfs.run``, ``srtfs.simulate``), checked as the command line
checks its options: InputError naming each."""

from __future__ import annotations

import warnings
from pathlib import Path

from srtfs.config import Config, load_config, with_values
from srtfs.config.models_sim import MAX_FLIGHTS
from srtfs.errors import InputError, said


def refuse_overwrite_with_resume(overwrite: bool, resume: bool) -> None:
    """A resume goes on with a store, an overwrite starts it again: not both."""
    if overwrite and resume:
        raise InputError(f"{said('--overwrite and --resume', 'overwrite=True and resume=True')} exclude "
                         "each other: a resume goes on with the flights stored, an overwrite flies them anew")


def check_arguments(cfg, flights, seed, workers, until, resume: bool = False, resumable: bool = True):
    """The API's arguments checked as the CLI checks its options (InputError naming each): a
    config (or its path), whole numbers, ``until`` an ``Until``; ``resumable`` False for
    ``simulate``, which has no resume to offer."""
    from numbers import Integral

    if not resume and isinstance(cfg, (str, Path)):
        cfg = load_config(cfg)
    if not resume and not isinstance(cfg, Config):
        got = "None" + ("; resume=True flies the rest of a stored run" if resumable else "") if cfg is None \
            else type(cfg).__name__
        raise InputError(f"config: expected a Config (srtfs.load_config(PATH)) or its path, got {got}")
    if not resume and cfg.assigned_since_checked():  # (validated as a file's values are)
        cfg = with_values(cfg, {})
    for name, value, low in (("flights", flights, 1), ("workers", workers, 1), ("seed", seed, None)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, Integral):
            raise InputError(f"{name}: expected a whole number, got {value!r}")
        if low is not None and value < low:
            raise InputError(f"{name}: must be at least {low}, got {value}")
        if name == "flights" and value > MAX_FLIGHTS:
            raise InputError(f"flights: at most {MAX_FLIGHTS:.0e} (a typo?), got {value}")
    if until is not None and not hasattr(until, "specs"):  # (the runner sits below the analysis)
        raise InputError(f"until: expected srtfs.analysis.convergence.Until([...criteria]), got {until!r}")
    return cfg, None if flights is None else int(flights), None if seed is None else int(seed), until


def warn_before_flying(cfg: Config) -> None:
    """From Python, the step warnings ``srtfs run`` gives before it flies
    (``srtfs.errors.FlightWarning``); the rocket's own (a margin below zero, a stack separating
    on the rail) are ``srtfs.analysis.rocket.flight_warnings(cfg)``, above this layer."""
    from srtfs.config.plausible import step_warnings
    from srtfs.errors import FlightWarning

    for text in step_warnings(cfg):
        warnings.warn(text, FlightWarning, stacklevel=4)


def warn_other_config(given, stored: Config, out: Path) -> None:
    """A resume flies the stored config: say so when the one given is another."""
    if given is None:
        return
    if isinstance(given, (str, Path)):
        given = load_config(given)
    if isinstance(given, Config) and given.resolved_yaml() != stored.resolved_yaml():
        warnings.warn(f"{out}: a resume flies the config stored in the store; the config given "
                      "differs from it and is not used", stacklevel=3)
