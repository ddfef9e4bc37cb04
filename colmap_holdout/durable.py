"""Durable writes: fsync of files and folders, and atomic replacement (below io/ and db/, which both write)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from colmap_holdout.errors import BadInputError


def current_umask() -> int:
    """The process umask (read by setting it, then restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def fsync_folder(folder: Path) -> None:
    """fsync a folder, so that the names created, renamed or removed in it survive a power cut."""
    descriptor = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def fsync_file(path: Path) -> None:
    """fsync a file's content (written by someone else: SQLite, pycolmap, shutil)."""
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def fsync_tree(root: Path) -> None:
    """fsync every regular file under ``root``, then every folder, bottom up, ``root`` last.

    Symlinks are not followed (a link's own name is covered by its folder's fsync). Call it
    on a finished staging folder before renaming it into place, then fsync the parent.
    """
    for folder, _subfolders, files in os.walk(root, topdown=False):
        for name in files:
            path = Path(folder) / name
            if not path.is_symlink():
                fsync_file(path)
        fsync_folder(Path(folder))


def write_atomic(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """``write`` a temporary file in the same folder; fsync it, rename it over ``path``, fsync the folder.

    A symlink at ``path`` is replaced, never followed, so nothing is written outside
    the chosen folder.
    """
    folder = path.parent
    if not folder.is_dir():
        raise BadInputError(f"output folder does not exist: {folder}")
    descriptor, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        os.fchmod(descriptor, 0o666 & ~current_umask())  # mkstemp's 0600 would hide results from the team
        with os.fdopen(descriptor, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
        fsync_folder(folder)
    except OSError as exc:
        Path(temporary).unlink(missing_ok=True)
        raise BadInputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
