"""A results store held in memory: what ``srtfs.simulate`` flies a batch into (docs/store.md).

The store's own writer (``StoreWriter``) and reader (``Results``) run unchanged on these
numpy-backed stand-ins for the few h5py File, Group and Dataset operations they use, so a batch
kept in memory holds exactly what its HDF5 file would: the same datasets, dtypes, fill values,
attributes and iteration order (HDF5 lists names in byte order; so do these). Nothing is
compressed, checksummed or written to disk, which makes a small batch's store cost a few
milliseconds instead of the ≈ 0.15 s the HDF5 library takes to create, fill and read back its
≈ 200 datasets.
"""

from __future__ import annotations

import numpy as np


class MemoryAttrs(dict):
    """Attributes: a dict listed in name order (h5py's default)."""

    def __iter__(self):
        return iter(sorted(super().keys()))

    def keys(self):
        return list(self)

    def items(self):
        return [(k, self[k]) for k in self]

    def values(self):
        return [self[k] for k in self]


class _Id:
    def __init__(self) -> None:
        self.valid = True


class MemoryDataset:
    """An n-d array with h5py's reading (copies), writing, resizing and fill value."""

    def __init__(self, name: str, data: np.ndarray, fillvalue=None, maxshape=None, chunks=None):
        self.name, self._data, self.fillvalue = name, data, fillvalue
        self.maxshape, self.chunks = maxshape, chunks
        self.attrs = MemoryAttrs()

    shape = property(lambda self: self._data.shape)
    dtype = property(lambda self: self._data.dtype)
    ndim = property(lambda self: self._data.ndim)
    size = property(lambda self: self._data.size)

    def __len__(self) -> int:
        return self._data.shape[0]

    def __getitem__(self, key):
        value = self._data[key]
        return value.copy() if isinstance(value, np.ndarray) else value

    def __setitem__(self, key, value) -> None:
        self._data[key] = value

    def resize(self, shape) -> None:
        shape = tuple(int(n) for n in (shape if np.ndim(shape) else (shape,)))
        fill = 0 if self.fillvalue is None else self.fillvalue
        grown = np.full(shape, fill, dtype=self._data.dtype)
        common = tuple(slice(0, min(a, b)) for a, b in zip(shape, self._data.shape, strict=True))
        grown[common] = self._data[common]
        self._data = grown


class MemoryGroup:
    """Named groups and datasets; paths with slashes, intermediate groups created as h5py does."""

    def __init__(self, name: str = "/") -> None:
        self.name = name
        self._items: dict[str, MemoryGroup | MemoryDataset] = {}
        self.attrs = MemoryAttrs()

    def _parent(self, path: str, create: bool = False) -> tuple[MemoryGroup, str]:
        *parents, leaf = path.strip("/").split("/")
        group = self
        for part in parents:
            if part not in group._items and create:
                group._items[part] = MemoryGroup(f"{group.name.rstrip('/')}/{part}")
            group = group._items[part]
            if not isinstance(group, MemoryGroup):
                raise KeyError(path)
        return group, leaf

    def _add(self, path: str, item):
        group, leaf = self._parent(path, create=True)
        if leaf in group._items:
            raise ValueError(f"unable to create {path!r}: name already exists")
        item.name = f"{group.name.rstrip('/')}/{leaf}"
        group._items[leaf] = item
        return item

    def create_group(self, name: str) -> MemoryGroup:
        return self._add(name, MemoryGroup())

    def create_dataset(self, name: str, shape=None, dtype=None, data=None, fillvalue=None,
                       maxshape=None, chunks=None, **storage) -> MemoryDataset:
        """``storage`` (compression, shuffle, fletcher32) changes nothing in memory."""
        if data is not None:
            array = np.array(data, dtype=dtype)
        else:
            array = np.full(shape, 0 if fillvalue is None else fillvalue, dtype=np.dtype(dtype))
        if chunks is True:
            chunks = array.shape
        return self._add(name, MemoryDataset(name, array, fillvalue, maxshape, chunks))

    def __getitem__(self, path: str):
        group, leaf = self._parent(path)
        return group._items[leaf]

    def get(self, path: str, default=None):
        try:
            return self[path]
        except KeyError:
            return default

    def __contains__(self, path: str) -> bool:
        try:
            self[path]
        except KeyError:
            return False
        return True

    def __delitem__(self, path: str) -> None:
        group, leaf = self._parent(path)
        del group._items[leaf]

    def move(self, source: str, dest: str) -> None:
        item = self[source]
        del self[source]
        self._add(dest, item)

    def __iter__(self):
        return iter(sorted(self._items))

    def __len__(self) -> int:
        return len(self._items)

    def keys(self):
        return list(self)

    def items(self):
        return [(k, self._items[k]) for k in self]

    def values(self):
        return [self._items[k] for k in self]


class MemoryFile(MemoryGroup):
    """The root group; ``flush`` has nothing to do, ``close`` leaves the data readable."""

    def __init__(self, label: str) -> None:
        super().__init__("/")
        self.filename = label
        self.id = _Id()

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self.id.valid = False

    def __enter__(self) -> MemoryFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def is_group(item) -> bool:
    """An h5py group or an in-memory one."""
    import h5py

    return isinstance(item, (h5py.Group, MemoryGroup))


def is_dataset(item) -> bool:
    """An h5py dataset or an in-memory one."""
    import h5py

    return isinstance(item, (h5py.Dataset, MemoryDataset))
