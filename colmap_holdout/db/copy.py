"""Copy-on-write: inputs are copied, never opened for writing; outputs appear atomically.

A command builds its output workspace in a hidden temporary folder beside the
destination and renames it into place at the end, so an interrupted run (Ctrl-C, kill)
never leaves a half-written folder under the destination's name. Before the rename the
whole folder is fsynced (every file, then every folder, bottom up), and the parent after
it, so a power cut leaves either no workspace or a complete one (``io/output.py``).
"""

from __future__ import annotations

import os
import shutil
import sqlite3
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TypeVar

from colmap_holdout.db.connection import database_error, open_readonly, pending_wal
from colmap_holdout.durable import current_umask, fsync_folder, fsync_tree
from colmap_holdout.errors import BadInputError

T = TypeVar("T")

#: Pages per backup step: large steps copy at file-copy speed.
BACKUP_PAGES = 1 << 14


def open_output(path: Path) -> sqlite3.Connection:
    """A connection to a database being built in a staging folder.

    The staging folder is the unit of atomicity (it is discarded on any failure, and
    renamed into place only when complete), so SQLite keeps no rollback journal and
    need not sync: a transaction is never rolled back into a database that is kept, and
    :func:`staged_folder` fsyncs the finished folder, database included, before the rename.
    """
    connection = sqlite3.connect(path.resolve().as_uri(), uri=True, isolation_level=None)
    connection.execute("PRAGMA journal_mode = OFF")
    connection.execute("PRAGMA synchronous = OFF")
    return connection


def finish_output(connection: sqlite3.Connection) -> None:
    """Close a staging database (its folder is fsynced as a whole by :func:`staged_folder`)."""
    connection.close()


def copy_database(source: Path, destination: Path) -> None:
    """Copy a database without ever opening it for writing (see :func:`copy_database_reading`)."""
    copy_database_reading(source, destination, lambda _: None)


def copy_database_reading(source: Path, destination: Path, read: Callable[[sqlite3.Connection], T]) -> T:
    """Copy a database without ever opening it for writing, and ``read`` it meanwhile.

    With no pending WAL the file is the whole database: it is copied as a file (at
    file-copy speed, in a worker thread) while a read-only connection holds SQLite's
    shared lock (rollback journal), and the file is checked to be unchanged afterwards.
    ``read`` runs on that connection during the copy, so what it reads is what was
    copied, at no extra wall time. A pending WAL is carried over through SQLite's backup
    API instead, and ``read`` then reads the copy. The copy is made inside a staging folder,
    which :func:`staged_folder` fsyncs as a whole.
    """
    from concurrent.futures import ThreadPoolExecutor  # 4 ms of imports that only a copy needs

    reader = open_readonly(source)
    try:
        if pending_wal(source):
            writer = sqlite3.connect(destination, isolation_level=None)
            try:
                reader.backup(writer, pages=BACKUP_PAGES)
                value = reading(writer, read, source)
            finally:
                writer.close()
        else:
            reader.execute("BEGIN")
            reader.execute("SELECT count(*) FROM sqlite_master").fetchone()  # takes the shared lock
            before = source.stat()
            with ThreadPoolExecutor(max_workers=1, thread_name_prefix="copy") as worker:
                copying = worker.submit(shutil.copyfile, source, destination)
                value = reading(reader, read, source)  # on an error, the pool still waits for the copy
            copying.result()
            after = source.stat()
            reader.execute("COMMIT")
            if (before.st_size, before.st_mtime_ns) != (after.st_size, after.st_mtime_ns) or pending_wal(source):
                raise BadInputError(f"database changed while it was being copied (is COLMAP writing?): {source}")
    except sqlite3.Error as exc:
        raise database_error(source, exc, "copy") from exc
    except OSError as exc:
        raise BadInputError(f"cannot copy {source} to {destination}: {exc.strerror or exc}") from exc
    finally:
        reader.close()
    return value


def reading(connection: sqlite3.Connection, read: Callable[[sqlite3.Connection], T], source: Path) -> T:
    """``read(connection)``, with its SQLite errors reported as reading ``source`` (not as copying it)."""
    try:
        return read(connection)
    except sqlite3.Error as exc:
        raise database_error(source, exc) from exc


def check_destination(destination: Path, force: bool) -> None:
    """An existing destination is replaced only with ``--force``; its parent must exist."""
    if (destination.exists() or destination.is_symlink()) and not force:
        raise BadInputError(f"output exists: {destination} (use --force to replace it)")
    if not destination.parent.is_dir():
        raise BadInputError(f"output folder's parent does not exist: {destination.parent}")


@contextmanager
def staged_folder(destination: Path, force: bool = False) -> Iterator[Path]:
    """Yield an empty hidden folder beside ``destination``; rename it into place on success.

    On any exception (including KeyboardInterrupt) the folder is removed and the
    destination is left as it was. With ``force`` an existing destination is replaced
    only once the new folder is complete. The finished folder is fsynced as a whole
    before the rename, and the parent folder after it (:func:`replace_folder`).
    """
    check_destination(destination, force)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{destination.name}.", suffix=".partial", dir=destination.parent))
    except OSError as exc:
        raise BadInputError(f"cannot create a folder beside {destination}: {exc.strerror or exc}") from exc
    os.chmod(staging, 0o777 & ~current_umask())  # mkdtemp makes it private; the result is an ordinary folder
    try:
        yield staging
        fsync_tree(staging)
        replace_folder(staging, destination, force)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def replace_folder(staging: Path, destination: Path, force: bool) -> None:
    """Move a finished staging folder to ``destination`` (set aside an old one with ``force``).

    The parent folder is fsynced once the new folder has its name, before the old one is removed.
    """
    check_destination(destination, force)
    old: Path | None = None
    if destination.exists() or destination.is_symlink():
        old = destination.with_name(f".{destination.name}.{os.getpid()}.old")
        os.replace(destination, old)
    try:
        os.replace(staging, destination)
    except OSError as exc:
        if old is not None:
            os.replace(old, destination)
        raise BadInputError(f"cannot move the output into place at {destination}: {exc.strerror or exc}") from exc
    fsync_folder(destination.parent)
    if old is not None:
        if old.is_dir() and not old.is_symlink():
            shutil.rmtree(old, ignore_errors=True)
        else:
            old.unlink(missing_ok=True)


def link_images(source_workspace: Path | None, staging: Path) -> Path | None:
    """Point ``staging/images`` at the source workspace's images (read-only use), if it has any."""
    if source_workspace is None:
        return None
    images = source_workspace / "images"
    if not images.is_dir():
        return None
    link = staging / "images"
    link.symlink_to(images.resolve(), target_is_directory=True)
    return link
