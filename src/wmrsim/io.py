"""Atomic file writes: a reader sees the old file or the whole new one, never half of one.

Each write goes to a temporary file in the target's own folder (same file system), is flushed and
fsynced, then moved over the target with ``os.replace`` (atomic on POSIX and Windows). On an error
the temporary file is removed and the target is left as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=1)
def _file_mode() -> int:
    """The mode ``open()`` gives a new file (0o666 less the umask); temporary files start at 0o600."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) for a library that writes by file name
    (``numpy.savez``, ``savefig``); it replaces ``path`` when the block ends without an error."""
    path = Path(path)
    with tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix,
                                     delete=False) as tmp:
        temp = Path(tmp.name)
    try:
        yield temp
        with open(temp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(temp, _file_mode())
        os.replace(temp, path)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    path = Path(path)
    tmp = tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp", delete=False)
    try:
        with tmp:
            tmp.write(data)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.chmod(tmp.name, _file_mode())
        os.replace(tmp.name, path)
    except BaseException:
        Path(tmp.name).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def folder_problem(directory: str | Path) -> str | None:
    """None when a new file can be written in ``directory`` (a folder that exists, or one that can be
    made); else why not, as a phrase naming the folder and the system's reason.

    The operating system has the last word (a read-only or virtual file system such as ``/proc``, a
    full disk, permissions, root included): a missing folder is made and a hidden empty file created
    in it, then both are removed again, so a check before a run leaves nothing behind."""
    directory = Path(directory)
    missing = []
    probe = directory
    while not probe.exists() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    try:
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return f"the folder {directory} cannot be made ({exc.strerror or exc})"
        try:
            handle, name = tempfile.mkstemp(dir=directory, prefix=".wmrsim-probe-")
        except OSError as exc:
            return f"no file can be written in the folder {directory} ({exc.strerror or exc})"
        os.close(handle)
        os.unlink(name)
        return None
    finally:
        for made in missing:  # the deepest first
            with contextlib.suppress(OSError):
                made.rmdir()


def output_problem(path: str | Path, *, folder: bool) -> str | None:
    """None when ``path`` can be written as a folder (``folder``) or as a file; else why not, a phrase
    to follow ``OPTION PATH: `` in an error message. Nothing is left behind (:func:`folder_problem`).

    A folder must be one or be creatable, with room for a new file; a file's folder must be so, and
    the file must not be a folder itself. Meant for the check before a run, so that a bad path costs
    no simulation."""
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        return "exists and is not a folder; expected a folder (it is made if missing)"
    if not folder and path.is_dir():
        return "is a folder; expected a file name"
    target = path if folder else path.parent
    existing = next((p for p in (target, *target.parents) if p.exists()), Path("."))
    if not existing.is_dir():
        return f"{existing} is a file, so the folder cannot be made"
    if not folder and path.exists() and not os.access(path, os.W_OK):
        return "exists and cannot be written (no write permission)"
    return folder_problem(target)
