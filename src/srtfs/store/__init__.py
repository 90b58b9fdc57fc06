"""The HDF5 results store (SPEC §3): create, append chunks, resume, read; schema version.

Layout, attributes and resume semantics: docs/store.md.
"""

from __future__ import annotations

from srtfs.store.layout import FORMAT, FORMAT_VERSION
from srtfs.store.reader import Results, TrajectoryArray, any_succeeded, open_results
from srtfs.store.writer import StoreWriter

__all__ = ["FORMAT", "FORMAT_VERSION", "Results", "StoreWriter", "TrajectoryArray", "any_succeeded",
           "open_results"]
