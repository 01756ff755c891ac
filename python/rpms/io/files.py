"""Writing files and folders so that a failure never leaves a half-written
or half-replaced result: the one home of rpms's atomic writes.

- :func:`publish` and :func:`atomic_text`: a file is written under a
  temporary name in its own folder, flushed to disk, then renamed over the
  target (a rename within one file system is atomic on POSIX), and the
  folder is synced so the rename itself survives a crash.
- :func:`staged_folder`: a whole output folder is written as a temporary
  sibling and swapped in only when complete, so a failing command leaves
  the earlier results exactly as they were.
- :class:`Outputs`: the one output-folder rule of every command that writes
  a folder. Each command declares the files it writes once (names or
  patterns); an ``out`` that is a file, or a folder holding anything else,
  is refused before any work, naming the folder and a few of the foreign
  files (swapping the folder in whole would lose them). :meth:`Outputs.claim`
  then holds the folder's lock (:mod:`rpms.io.lock`, one writer per folder)
  and :meth:`Outputs.staged` computes the folder in a staged sibling and
  swaps it in whole. Study folders are written in place and resume
  (:mod:`rpms.study.storage`); they take the same check and lock.

When a writer takes a folder's lock, what a dead writer left beside it
(staging folders, an earlier folder moved aside for a swap) is swept: the
lock says no live writer is using them.

Errors name the target, never the temporary name.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path
from typing import TextIO

from rpms.io import lock as _lock

#: The random part of a staging or moved-aside folder's name: 6 bytes, hex.
_TOKEN_BYTES = 6


def make_folders(folder) -> tuple[Path, ...]:
    """Makes ``folder`` and its missing parents; returns the folders made,
    deepest first (for :func:`remove_empty`)."""
    folder = Path(folder)
    made = []
    f = folder
    while not f.exists():
        made.append(f)
        f = f.parent
    for f in reversed(made):
        f.mkdir(exist_ok=True)
    return tuple(made)


def remove_empty(folders) -> None:
    """Removes ``folders`` (deepest first, as :func:`make_folders` gives
    them) while they are empty: what a command that wrote nothing made."""
    for f in folders:
        try:
            f.rmdir()
        except OSError:
            return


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
    out = Path(os.path.realpath(out))  # through a symbolic link: swap the folder, keep the link
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.with_name(f".{out.name}.{secrets.token_hex(_TOKEN_BYTES)}.staging")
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
    old = out.with_name(f".{out.name}.{secrets.token_hex(_TOKEN_BYTES)}.old") if out.exists() else None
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


def sweep_beside(out) -> None:
    """Removes the staging folders a dead writer left beside ``out``, and the
    earlier folder it moved aside for a swap: put back as ``out`` when the
    writer died between the swap's two renames (``out`` missing), removed
    otherwise. Call only while holding ``out``'s lock."""
    out = Path(os.path.realpath(out))
    if not out.parent.is_dir():
        return
    pattern = re.compile(rf"\.{re.escape(out.name)}\.[0-9a-f]{{{2 * _TOKEN_BYTES}}}\.(staging|old)")
    aside = []
    for p in out.parent.iterdir():
        m = pattern.fullmatch(p.name)
        if m is None:
            continue
        if m.group(1) == "old":
            aside.append(p)
        else:
            shutil.rmtree(p, ignore_errors=True)
    if aside and not out.exists():
        newest = max(aside, key=lambda p: p.stat().st_mtime)
        os.replace(newest, out)
        aside.remove(newest)
    for p in aside:
        shutil.rmtree(p, ignore_errors=True)


@dataclass(frozen=True)
class Outputs:
    """What a command writes into its output folder, declared once.

    ``command`` is how the user started it (``"rpms certify"``) and names
    the lock's holder; ``names`` are the folder's entries it writes, file
    names or :mod:`fnmatch` patterns (``"chunk-*.parquet"``)."""

    command: str
    names: tuple[str, ...]

    def owns(self, name: str) -> bool:
        """Whether the entry ``name`` of an output folder is the command's."""
        return any(fnmatchcase(name, p) for p in self.names)

    def foreign(self, folder) -> list[str]:
        """The entries of ``folder`` the command does not write, sorted
        (sub-folders with a trailing ``/``)."""
        folder = Path(folder)
        if not folder.is_dir():
            return []
        return sorted(p.name + ("/" if p.is_dir() else "") for p in folder.iterdir() if not self.owns(p.name))

    def check(self, out, *, foreign: bool = True, why: str = "the folder is replaced whole") -> Path:
        """``out`` as a path, refused (``ValueError`` starting ``out:``) if it
        is a file or lies under one, or, with ``foreign``, if it holds
        entries the command does not write (``why`` says what would happen
        to them). Writes nothing."""
        out = Path(out)
        target = Path(os.path.abspath(out))
        if not target.name:
            raise ValueError(f"out: {out} cannot be an output folder; give a folder below it")
        if target.exists() and not target.is_dir():
            raise ValueError(f"out: {out} is a file, not a folder; give a new folder or one holding only "
                             f"{self.command}'s outputs")
        for parent in target.parents:
            if parent.exists():
                if not parent.is_dir():
                    raise ValueError(f"out: {parent} is a file, so {out} cannot be a folder")
                break
        others = self.foreign(target) if foreign else []
        if others:
            shown = ", ".join(others[:5]) + (f", ... ({len(others)} in all)" if len(others) > 5 else "")
            raise ValueError(f"out: {out} holds files {self.command} does not write ({shown}); {why}, so choose "
                             "a new or empty folder")
        return out

    @contextmanager
    def claim(self, out, *, foreign: bool = True, why: str = "the folder is replaced whole") -> Iterator[Path]:
        """Checks ``out`` (:meth:`check`), then holds its lock while the
        block runs (:func:`rpms.io.lock.holding`): another live writer is
        refused, a dead one's lock is taken over and what it left beside
        the folder swept (:func:`sweep_beside`); the check is repeated
        under the lock. The lock's parent folders are made, and removed
        again when still empty at the end. Re-entrant: a block within a
        claim of the same folder neither locks nor sweeps again."""
        out = self.check(out, foreign=foreign, why=why)
        made = () if _lock.is_held(out) else make_folders(_lock.lock_path(out).parent)
        try:
            with _lock.holding(out, self.command) as taken:
                if taken:
                    sweep_beside(out)
                    out = self.check(out, foreign=foreign, why=why)
                yield out
        finally:
            remove_empty(made)  # the parents made for the lock, when nothing was written

    @contextmanager
    def staged(self, out) -> Iterator[Path]:
        """A staged folder to write the command's outputs into, swapped in
        whole for ``out`` when the block ends without an error
        (:func:`staged_folder`), all under :meth:`claim`."""
        with self.claim(out) as out, staged_folder(out) as stage:
            yield stage
