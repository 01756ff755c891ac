"""Writing files and folders so that a failure never leaves a half-written
or half-replaced result: the one home of rpms's atomic writes.

- :func:`publish` and :func:`atomic_text`: a file is written under a
  temporary name in its own folder, flushed to disk, then renamed over the
  target (a rename within one file system is atomic on POSIX), and the
  folder is synced so the rename itself survives a crash.
- :func:`staged_folder`: a whole output folder is written as a temporary
  sibling and swapped in only when complete, so a failing command leaves
  the earlier results exactly as they were.

Errors name the target, never the temporary name.
"""

from __future__ import annotations

import os
import secrets
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO


def fsync_folder(folder: Path) -> None:
    """Flushes a folder's entries (renames, new files) to disk."""
    if os.name != "posix":
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems cannot sync a folder; the files are complete anyway
    finally:
        os.close(fd)


def _temporary_name(path: Path) -> Path:
    # Same folder, so os.replace is a rename within one file system.
    return path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")


def _named(exc: OSError, path: Path) -> OSError:
    """The same OS error, naming the target rather than the temporary file."""
    out = type(exc)(exc.errno, f"cannot write {path}: {exc.strerror or exc}")
    out.filename = str(path)
    return out


def publish(path, write: Callable[[Path], object]) -> None:
    """Writes ``path`` through ``write(tmp)`` (any writer that takes a path),
    then syncs and renames: ``path`` never holds a partial file, and on any
    error it is left as it was."""
    path = Path(path)
    tmp = _temporary_name(path)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise _named(exc, path) from exc
    finally:
        tmp.unlink(missing_ok=True)
    fsync_folder(path.parent)


@contextmanager
def atomic_text(path) -> Iterator[TextIO]:
    """A text handle (UTF-8, ``\\n`` line ends) on a temporary file that
    replaces ``path`` only once completely written and synced; on any error
    the temporary file is removed and ``path`` is untouched."""
    path = Path(path)
    tmp = _temporary_name(path)
    created = False
    try:
        # "x": an unlikely name clash fails instead of clobbering.
        with open(tmp, "x", encoding="utf-8", newline="\n") as fh:
            created = True
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        if created:
            tmp.unlink(missing_ok=True)
        raise _named(exc, path) from exc
    except BaseException:
        if created:
            tmp.unlink(missing_ok=True)
        raise
    fsync_folder(path.parent)


@contextmanager
def staged_folder(out) -> Iterator[Path]:
    """A fresh temporary folder beside ``out`` to write every output into.
    When the block ends without an error, the temporary folder replaces
    ``out`` whole (files of an earlier run that this one does not write are
    gone with the old folder); on any error, or Ctrl-C, it is removed and
    ``out`` is left exactly as it was."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.with_name(f".{out.name}.{secrets.token_hex(6)}.staging")
    stage.mkdir()
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    try:
        replace_folder(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def replace_folder(stage, out) -> None:
    """Swaps the complete folder ``stage`` in as ``out`` (the earlier ``out``,
    if any, is removed once the swap is done); on an error both are left as
    they were."""
    stage, out = Path(stage), Path(out)
    old = out.with_name(f".{out.name}.{secrets.token_hex(6)}.old") if out.exists() else None
    try:
        if old is not None:
            os.replace(out, old)
        os.replace(stage, out)
    except BaseException as exc:  # Ctrl-C between the two renames too
        if old is not None and not out.exists():
            os.replace(old, out)  # put the earlier results back
        if isinstance(exc, OSError):
            raise _named(exc, out) from exc
        raise
    fsync_folder(out.parent)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
