"""What libhdf5 cannot survive reading in an HDF5 file, found before any read.

A store's string attributes (``config_yaml``, every ``units``, ``status_codes``, ...) live in
HDF5's global heap collections ("GCOL"), which carry no checksum. libhdf5 (2.0 and earlier)
walks a collection's objects when it first reads one of them, advancing by each object's
stored size; an object header damaged to index 0 and size 0 (zeroed, or a neighbour's size
flipped so that the walk lands in the collection's zeroed free space) makes that walk stand
still: the read never returns, and it holds the interpreter, so nothing in the process can stop
it. ``damage`` walks every collection the same way, in Python, and says what it found instead
(``store.heaps.check`` raises the damaged-store error with it; the weather readers name the
file). It also names a chunk index that gives a checksummed chunk fewer than 4 bytes (a zeroed
size), on which libhdf5 crashes (Fletcher-32 read before the chunk's buffer).

The collections are found by their signature outside the datasets' stored data (chunks and
contiguous storage, from the chunk indexes; the whole file when those cannot be read): a
collection is metadata and lies outside them, so one damage (a flipped byte in a collection, or
in a chunk index that then misplaces a chunk) never hides a damaged collection. A file is
checked once per version (path, size, modification time): the trajectory reads that open it
again cost a ``stat``.
"""

from __future__ import annotations

import os
import struct

import h5py

SIGNATURE = b"GCOL\x01"  # magic and version 1 (the only version)
BLOCK = 1 << 22  # bytes read at a time while looking for signatures
_checked: dict[tuple, tuple] = {}  # (path, dev, inode, size, mtime) -> (stalled offset, short)


def damage(f: h5py.File) -> str | None:
    """What libhdf5 could not survive reading in ``f`` (any HDF5 file), in words, or None."""
    name = f.filename
    st = os.stat(name)
    key = (os.path.realpath(name), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    if key not in _checked:
        if len(_checked) >= 256:
            _checked.clear()
        gaps, short = _gaps(f, st.st_size)
        where = stalled_collection(name, gaps, _length_size(f))
        _checked[key] = (where, short)
    where, short = _checked[key]
    if where is not None:
        return (f"the heap of its string attributes at byte {where:,} is damaged (HDF5 would never "
                "finish reading it)")
    if short is not None:
        return f"the chunk index of {short} gives a chunk of under 4 bytes (HDF5 would crash reading it)"
    return None


def is_store_like(f: h5py.File) -> bool:
    """Whether ``f`` is laid out as a results store or a sweep's summary file (its groups'
    names, which need no string attribute read)."""
    try:
        return is_sweep(f) or "events" in f or "params" in f
    except Exception:  # noqa: BLE001 - a damaged root group
        return False


def is_sweep(f: h5py.File) -> bool:
    """Whether ``f`` is laid out as the summary file of `srtfs sweep` (its groups' names, which
    need no string attribute read): a /summary group and no /events."""
    try:
        return "summary" in f and "events" not in f
    except Exception:  # noqa: BLE001 - a damaged root group: a store's message
        return False


def stalls(collection: bytes, length: int = 8) -> bool:
    """Whether libhdf5's walk over the objects of ``collection`` (a collection's bytes, from its
    signature, as many as its header says) stands still (H5HG__cache_heap_deserialize)."""
    header = 8 + length  # signature, version, 3 reserved, the collection's size
    object_header = 8 + length  # index (2), references (2), 4 reserved, the object's size
    end, p = len(collection), header
    while p < end:
        if p + object_header > end:  # too little left for an object: free space
            return False
        index = struct.unpack_from("<H", collection, p)[0]
        size = int.from_bytes(collection[p + 8:p + 8 + length], "little")
        need = object_header + -(-size // 8) * 8 if index else size  # (index 0: the free space)
        if need > end - p:  # HDF5: "ran off end of input buffer" (an error, not a hang)
            return False
        if need == 0:
            return True
        p += need
    return False


def stalled_collection(name, gaps, length: int = 8) -> int | None:
    """The file offset of the first collection in ``gaps`` ((start, end) byte ranges) whose walk
    stands still, or None."""
    with open(name, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        for start, end in gaps:
            for offset in _signatures(fh, start, end):
                fh.seek(offset + 8)
                stored = int.from_bytes(fh.read(length), "little")
                if not 8 + length <= stored <= size - offset:
                    continue  # HDF5 refuses it (a bad size): no walk
                fh.seek(offset)
                if stalls(fh.read(stored), length):
                    return offset
    return None


def _signatures(fh, start: int, end: int):
    """Offsets of SIGNATURE within [start, end) of the open file."""
    at = start
    while at < end:
        fh.seek(at)
        block = fh.read(min(BLOCK, end - at) + len(SIGNATURE) - 1)
        found = block.find(SIGNATURE)
        while found != -1:
            if at + found < end:
                yield at + found
            found = block.find(SIGNATURE, found + 1)
        if len(block) < len(SIGNATURE):
            return
        at += BLOCK


def _gaps(f: h5py.File, size: int) -> tuple[list[tuple[int, int]], str | None]:
    """The byte ranges outside every dataset's stored data (the whole file when the chunk
    indexes cannot be read: the reader says how, once no collection stalls), and the first
    dataset whose chunk index gives a checksummed chunk of fewer than 4 bytes (its checksum's
    own size: libhdf5 2.0 reads before the chunk's buffer then, and crashes)."""
    extents, short = [], []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            dsid = obj.id
            if obj.chunks is not None:
                checksummed = obj.fletcher32

                def chunk(c):
                    extents.append((c.byte_offset, c.byte_offset + c.size))
                    if checksummed and c.size < 4 and not short:
                        short.append(name)
                dsid.chunk_iter(chunk)
            elif (offset := dsid.get_offset()) is not None:
                extents.append((offset, offset + dsid.get_storage_size()))

    try:
        f.visititems(visit)
    except Exception:  # noqa: BLE001 - any damage: look everywhere
        return [(0, size)], (short or [None])[0]
    gaps, at = [], 0
    for start, end in sorted(extents):
        if start > at:
            gaps.append((at, min(start, size)))
        at = max(at, end)
    if at < size:
        gaps.append((at, size))
    return gaps, (short or [None])[0]


def _length_size(f: h5py.File) -> int:
    """The file's size of lengths (8 in every file h5py writes by default)."""
    try:
        return int(f.id.get_create_plist().get_sizes()[1])
    except Exception:  # noqa: BLE001 - HDF5's own checks will speak
        return 8
