"""Opening COLMAP databases safely: read-only for inputs, with schema checks."""

from __future__ import annotations

import sqlite3
import struct
from pathlib import Path

from colmap_holdout.errors import BadInputError

#: Tables every COLMAP database has, from 3.x to 4.x.
CORE_TABLES = frozenset({"cameras", "images", "keypoints", "descriptors", "matches", "two_view_geometries"})
#: Tables that pycolmap 4.x adds.
V4_TABLES = frozenset({"rigs", "frames", "pose_priors"})

SQLITE_MAGIC = b"SQLite format 3\x00"
#: How long to wait for another process's write lock before calling the database locked.
LOCK_TIMEOUT_S = 1.0


def uses_wal(path: Path) -> bool:
    """True when the file header says write-ahead logging (bytes 18 and 19 are 2)."""
    with path.open("rb") as handle:
        header = handle.read(20)
    return len(header) == 20 and header[18] == 2 and header[19] == 2


def pending_wal(path: Path) -> bool:
    """True when a non-empty ``-wal`` file beside the database holds pages not yet in it."""
    wal = path.with_name(path.name + "-wal")
    return wal.is_file() and wal.stat().st_size > 0


def readonly_uri(path: Path) -> str:
    """A URI that can never write to the database or create files beside it.

    COLMAP 4 databases use WAL; a plain read-only open of one creates ``-wal``/``-shm``
    files in the input folder. With no pending WAL the file is complete, so it is
    opened as immutable; with a pending WAL the writer's side files already exist.
    A rollback-journal database is opened ``mode=ro``: readers create no files there,
    and SQLite's locks still apply, so a database another process is writing is
    reported as locked instead of being read half-written.
    """
    if not uses_wal(path):
        mode = "mode=ro"
    else:
        mode = "mode=ro" if pending_wal(path) else "immutable=1"
    return f"{path.resolve().as_uri()}?{mode}"


#: SQLite's lock bytes in the database file (PENDING, RESERVED, then the SHARED range) ...
PENDING_BYTE = 0x40000000
LOCK_RANGE = 2 + 510
#: ... and the WAL writer's lock byte in the ``-shm`` file (unix VFS: (22 + 8) * 4).
SHM_WRITE_LOCK_BYTE = 120


def write_locked(path: Path, start: int, length: int) -> bool:
    """True when another process holds a POSIX write lock on bytes ``[start, start + length)``.

    This only asks the kernel (``F_GETLK``); it never takes a lock or writes. Locks held by
    this same process are invisible to it; SQLite itself detects those in rollback mode.
    """
    try:
        import fcntl
    except ImportError:  # not POSIX
        return False
    layout = "hhqqi4x"  # struct flock on 64-bit Linux: type, whence, start, len, pid
    request = struct.pack(layout, fcntl.F_RDLCK, 0, start, length, 0)
    try:
        with path.open("rb") as handle:
            answer = fcntl.fcntl(handle.fileno(), fcntl.F_GETLK, request)
    except OSError:
        return False
    return bool(struct.unpack(layout, answer)[0] != fcntl.F_UNLCK)


def check_unlocked(path: Path) -> None:
    """Raise :class:`BadInputError` when another process is writing to the database."""
    shm = path.with_name(path.name + "-shm")
    if write_locked(path, PENDING_BYTE, LOCK_RANGE) or (
            shm.is_file() and write_locked(shm, SHM_WRITE_LOCK_BYTE, 1)):
        raise BadInputError(f"database is locked by another process (is COLMAP writing to it?): {path}")


def database_error(path: Path, exc: sqlite3.Error, doing: str = "read") -> BadInputError:
    """One clear line for an SQLite failure on ``path``."""
    text = str(exc)
    if "locked" in text or "busy" in text:
        return BadInputError(f"database is locked by another process (is COLMAP writing to it?): {path}")
    if "readonly" in text.replace(" ", "") or "rollback" in text:
        return BadInputError(f"database has an unfinished write (hot journal); open it in COLMAP first: {path}")
    return BadInputError(f"cannot {doing} database {path}: {text}")


def open_readonly(path: Path) -> sqlite3.Connection:
    """Open a database for reading only: the file can never be modified through it."""
    if not path.is_file():
        raise BadInputError(f"database not found: {path}")
    with path.open("rb") as handle:
        if handle.read(len(SQLITE_MAGIC)) != SQLITE_MAGIC:
            raise BadInputError(f"not an SQLite database: {path}")
    check_unlocked(path)
    try:
        connection = sqlite3.connect(readonly_uri(path), uri=True, timeout=LOCK_TIMEOUT_S)
        connection.execute("SELECT count(*) FROM sqlite_master").fetchone()
    except sqlite3.Error as exc:
        raise database_error(path, exc) from exc
    return connection


def table_names(connection: sqlite3.Connection) -> set[str]:
    """The names of the tables in a database."""
    rows = connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
    return {str(row[0]) for row in rows}


def require_colmap_schema(connection: sqlite3.Connection, path: Path) -> set[str]:
    """Raise :class:`BadInputError` unless the database has COLMAP's core tables."""
    try:
        tables = table_names(connection)
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read database {path}: {exc}") from exc
    missing = sorted(CORE_TABLES - tables)
    if missing:
        raise BadInputError(f"not a COLMAP database (no table {missing[0]!r}): {path}")
    return tables
