"""The one pint unit registry of srtfs (configs, file headers, command-line values).

Built on first use (importing srtfs stays cheap) and cached on disk by pint itself
(``cache_folder=":auto:"``, the user's cache folder): parsing pint's definitions costs about
half a second, loading them from the cache a fifth of that — most of a one-flight process.
Without a writable cache folder the registry is built without one.
"""

from __future__ import annotations

from functools import lru_cache


@lru_cache(maxsize=1)
def registry():
    import pint

    try:
        return pint.UnitRegistry(cache_folder=":auto:")
    except Exception:  # noqa: BLE001 - no usable cache folder: parse the definitions
        return pint.UnitRegistry()
