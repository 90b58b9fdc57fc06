"""A store or sweep file libhdf5 could not survive reading, refused when it is opened, before
any read (``formats.heaps`` finds the damage: a global heap whose walk stands still, a chunk
index giving a checksummed chunk under 4 bytes)."""

from __future__ import annotations

import h5py

from srtfs.formats.heaps import damage, is_sweep


def check(f: h5py.File, path) -> None:
    """StoreError (damaged store, or damaged sweep file) when libhdf5 would never finish reading
    a collection of ``f``, or would crash reading a chunk its index gives fewer bytes than its
    checksum."""
    what = damage(f)
    if what is not None:
        from srtfs.store.layout import damaged, damaged_sweep

        raise damaged_sweep(path, what) if is_sweep(f) else damaged(path, what, repairable=False)
