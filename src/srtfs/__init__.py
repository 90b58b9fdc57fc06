"""srtfs: Monte Carlo flight simulation for high-power and sounding rockets.

The command line is a skin over this library::

    import srtfs
    cfg = srtfs.load_config("config.yaml")
    res = srtfs.simulate(cfg, flights=1000, seed=1)
"""

from __future__ import annotations

from srtfs._version import __version__

__all__ = ["__version__", "load_config", "simulate", "run", "open_results", "standard_atmosphere", "cep", "import_ork",
           "Progress"]


def __getattr__(name: str):  # lazy: `import srtfs` stays cheap for the CLI and for workers
    if name == "load_config":
        from srtfs.config import load_config

        return load_config
    if name == "standard_atmosphere":
        from srtfs.core.atmosphere import standard_atmosphere

        return standard_atmosphere
    if name in ("simulate", "run", "Progress"):
        from srtfs import runner

        return getattr(runner, name)
    if name == "open_results":
        from srtfs.store import open_results

        return open_results
    if name == "cep":
        from srtfs.analysis.cep import cep

        return cep
    if name == "import_ork":
        from srtfs.importer import import_ork

        return import_ork
    raise AttributeError(f"module 'srtfs' has no attribute {name!r}")


def __dir__() -> list[str]:  # the lazy names too: a notebook's tab completion offers them
    return sorted({*globals(), *__all__})
