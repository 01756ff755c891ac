"""One writer per output folder: an advisory lock file beside the folder.

Where the lock lives: beside the output folder, as ``.NAME.lock`` in its
parent, for every command. Most commands compute their folder as a staged
sibling and swap it in whole, and a study under ``--new`` swaps its staging
folder in for the old study: a lock inside the folder would be swapped out
with it while its writer still runs. Beside the folder it stays put
through every swap, and one rule serves every command.

The lock file holds its holder's pid, host, command and start time (JSON),
and the holder keeps an exclusive :func:`fcntl.flock` on it while it
writes. The kernel drops a flock when its process ends, however it ends
(``kill -9`` included), so the flock, not the pid, tells a live holder from
a dead one, also when the pid has since been reused:

- a flock that cannot be taken: a live writer; refused, naming it;
- a lock file whose flock can be taken but that names a holder: left by a
  writer that is gone; taken over with a loud :class:`StaleLockWarning`
  (and :mod:`rpms.io.files` then sweeps what that writer left).

A holder releases by removing the file while it still holds the flock,
then closing it; a writer that opened the old file just before checks,
once it holds the flock, that the path still names the file it locked, and
starts again otherwise, so two writers never hold two different files.

Locks are re-entrant within a thread: a command that holds its folder's
lock calls API functions that take it again; another thread of the same
process is refused like another process. Where ``fcntl`` is missing
(not POSIX) the lock file is created exclusively instead, and one that
exists is refused naming its holder, with the hint to delete it once that
process is gone (a dead holder cannot be told from a live one there).
Over NFS, Linux maps flock to the server's byte-range locks (since Linux
2.6.12; not verified for every server).
"""

from __future__ import annotations

import datetime
import json
import os
import socket
import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # not POSIX
    fcntl = None  # type: ignore[assignment]


class StaleLockWarning(UserWarning):
    """An output folder's lock was left by a writer that is gone and has
    been taken over."""


#: Lock file path -> (open descriptor, holding thread's id), for the locks
#: this process holds.
_HELD: dict[str, tuple[int, int]] = {}

#: The most of a lock file that is read: its JSON is about 150 bytes.
_MAX_LOCK_BYTES = 4096


def lock_path(out) -> Path:
    """The lock file of the output folder ``out``: ``.NAME.lock`` beside it
    (beside the folder a symbolic link points to, so that every path to one
    folder meets one lock)."""
    out = Path(os.path.realpath(out))
    return out.with_name(f".{out.name}.lock")


def holder(info: dict) -> str:
    """``rpms study (pid 1234 on host, since 2026-01-01 12:00:00 UTC)``."""
    if not info:
        return "an rpms command (its lock file is unreadable)"
    return (f"{info.get('command', 'an rpms command')} (pid {info.get('pid', '?')} on {info.get('host', '?')}, "
            f"since {info.get('since', '?')})")


def _read_info(fd: int) -> dict | None:
    """The holder a lock file names; None when it is empty (its writer had
    not yet written it), ``{}`` when it is unreadable."""
    raw = os.pread(fd, _MAX_LOCK_BYTES, 0)
    if not raw.strip():
        return None
    try:
        info = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return {}
    return info if isinstance(info, dict) else {}


def _info(command: str) -> bytes:
    since = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    return json.dumps({"command": command, "pid": os.getpid(), "host": socket.gethostname(),
                       "since": since}).encode("utf-8")


def _busy(out, info: dict | None, hint: str = "wait for it to finish or choose another folder") -> ValueError:
    who = holder(info) if info is not None else "another rpms process (starting)"
    return ValueError(f"out: {out} is being written by {who}; {hint}")


def _acquire_flock(path: Path, out, command: str) -> int:
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            info = _read_info(fd)
            os.close(fd)
            raise _busy(out, info) from None
        except BaseException:
            os.close(fd)
            raise
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if not same:  # released (removed) between our open and our flock: start again
            os.close(fd)
            continue
        try:
            previous = _read_info(fd)
            if previous is not None:
                warnings.warn(f"out: {out} was being written by {holder(previous)}, which stopped without "
                              "finishing; taking over its lock and sweeping what it left", StaleLockWarning,
                              stacklevel=4)
            # Not fsynced: the name serves messages only; after a crash the
            # flock is gone anyway and an empty file is taken over silently.
            os.ftruncate(fd, 0)
            os.pwrite(fd, _info(command), 0)
        except BaseException:
            _release(path, fd)
            raise
        return fd


def _acquire_exclusive(path: Path, out, command: str) -> int:
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        try:
            fd = os.open(path, os.O_RDONLY)
        except FileNotFoundError:  # released meanwhile
            return _acquire_exclusive(path, out, command)
        info = _read_info(fd)
        os.close(fd)
        raise _busy(out, info, f"wait for it to finish; if that process is no longer running, delete {path}") from None
    os.write(fd, _info(command))
    return fd


def _release(path: Path, fd: int) -> None:
    try:
        os.unlink(path)  # while the flock is still held: see the module docstring
    except FileNotFoundError:
        pass
    finally:
        os.close(fd)


def is_held(out) -> bool:
    """Whether this process holds the lock of ``out``."""
    return str(lock_path(out)) in _HELD


@contextmanager
def holding(out, command: str) -> Iterator[bool]:
    """Holds the lock of the output folder ``out`` for ``command`` (e.g.
    ``"rpms study"``) while the block runs, and releases it however the
    block ends (an error, Ctrl-C). Yields whether the lock was taken here
    (False: this process held it already).

    Raises ``ValueError`` (``out: ... is being written by ...``) when
    another live writer holds it; warns with :class:`StaleLockWarning`
    when a dead writer's lock is taken over. The folder's parent must
    exist (:meth:`rpms.io.files.Outputs.claim` makes it)."""
    path = lock_path(out)
    key = str(path)
    if key in _HELD:
        fd, thread = _HELD[key]
        if thread != threading.get_ident():  # re-entrant within a thread, one writer across threads
            info = _read_info(fd) or {}
            info["command"] = f"{info.get('command', 'an rpms command')} in another thread"
            raise _busy(out, info)
        yield False
        return
    try:
        fd = (_acquire_flock if fcntl is not None else _acquire_exclusive)(path, out, command)
    except OSError as exc:
        raise ValueError(f"out: cannot lock {out} ({path}): {exc.strerror or exc}") from None
    _HELD[key] = (fd, threading.get_ident())
    try:
        yield True
    finally:
        del _HELD[key]
        _release(path, fd)
