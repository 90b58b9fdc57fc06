"""The engine's cache folders: a new one deletes the folders beside it unused for 30 days."""

from __future__ import annotations

import os
import time

from srtfs.core import _jit


def _folder(parent, name, age_days):
    path = parent / name
    (path / "core_x").mkdir(parents=True)
    (path / "core_x" / "kernel.fly_one-1.py311.nbi").write_bytes(b"x")
    when = time.time() - age_days * 86400.0
    os.utime(path, (when, when))
    return path


def test_stale_engine_folders_are_deleted_and_the_rest_kept(tmp_path):
    current = _folder(tmp_path, "srtfs-engine-aaaaaaaaaaaa", 0)
    stale = _folder(tmp_path, "srtfs-engine-bbbbbbbbbbbb", 45)
    recent = _folder(tmp_path, "srtfs-engine-cccccccccccc", 10)
    other = _folder(tmp_path, "numba-cache-of-something-else", 400)  # not srtfs's: never touched
    old_current = _folder(tmp_path / "sub", "srtfs-engine-dddddddddddd", 90)
    gone = _jit.prune(old_current)  # the folder itself is never deleted, however old
    assert gone == [] and old_current.is_dir()
    gone = _jit.prune(current)
    assert gone == [stale]
    assert not stale.exists() and current.is_dir() and recent.is_dir() and other.is_dir()


def test_a_process_marks_its_folder_used(tmp_path):
    folder = _folder(tmp_path, "srtfs-engine-eeeeeeeeeeee", 60)
    stale = _folder(tmp_path, "srtfs-engine-ffffffffffff", 60)
    _jit._mark_used(folder, created=False)  # an existing folder: marked, nothing pruned
    assert time.time() - folder.stat().st_mtime < 60 and stale.is_dir()
    _jit._mark_used(folder, created=True)
    assert not stale.exists()
