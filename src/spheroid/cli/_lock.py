"""One writer per output folder: an operating-system lock beside the folder.

:func:`acquire` takes the lock of an ``--out`` folder before the command looks at the
folder; a second command given the same folder while the first still runs is refused
(:class:`~spheroid.ConfigError`: "is being written by another spheroid command (pid N,
`spheroid fit ...`)"), and nothing in the folder is touched by it.

The lock is a small file ``.NAME.lock`` in the folder's parent (beside the folder, not in
it: some commands build their folder elsewhere and rename it into place, and
``--overwrite`` empties the folder), holding the pid, the host and the command line of
its owner. It is locked with ``flock`` (POSIX): the kernel releases it when the owner
exits, however it exits (Ctrl-C, a crash, ``kill -9``), so a lock is never stale. Where
``flock`` is unavailable (Windows, a file system without locks) the file itself is the
lock, created with ``O_EXCL``; a lock file whose owner (same host) no longer runs is
stale and taken over. The file is removed when its owner releases it.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from pathlib import Path

from ..core.errors import ConfigError

__all__ = ["FolderLock", "acquire", "lock_path", "INSIDE"]

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


#: the lock file inside an existing folder whose parent is not writable
INSIDE = ".spheroid.lock"


def lock_path(folder: str | Path) -> Path:
    """The lock file of ``folder``: ``.NAME.lock`` beside it, or :data:`INSIDE` in it
    when the folder exists and its parent cannot be written."""
    folder = Path(os.path.realpath(folder))  # one lock whatever the spelling or symlink
    parent = folder.parent
    if folder.is_dir() and parent.is_dir() and not os.access(parent, os.W_OK | os.X_OK) \
            and os.access(folder, os.W_OK | os.X_OK):
        return folder / INSIDE
    return folder.with_name(f".{folder.name}.lock")


def _owner_text(info: dict) -> str:
    bits = [f"pid {info.get('pid', '?')}"]
    if info.get("host") and info.get("host") != socket.gethostname():
        bits.append(f"on {info['host']}")
    if info.get("command"):
        bits.append(f"`{info['command']}`")
    if info.get("started"):
        bits.append(f"started {info['started']}")
    return ", ".join(bits)


def _read_info(path: Path) -> dict:
    try:
        return json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        return {}


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


class FolderLock:
    """The held lock of one output folder; :meth:`release` (or exiting the process)
    frees it."""

    def __init__(self, folder: Path, path: Path, fd: int, flock: bool):
        self.folder = folder
        self.path = path
        self.fd = fd
        self.flock = flock

    def release(self) -> None:
        """Remove the lock file and free the lock (idempotent)."""
        if self.fd < 0:
            return
        try:
            os.unlink(self.path)   # while still holding it: no one can lock a dead inode
        except OSError:
            pass
        try:
            os.close(self.fd)
        except OSError:
            pass
        self.fd = -1

    def __enter__(self) -> FolderLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _refuse(folder: Path, info: dict) -> ConfigError:
    return ConfigError(f"--out {str(folder)!r} is being written by another spheroid command "
                       f"({_owner_text(info)}); wait for it to finish or give another "
                       "--out folder")


def _info() -> dict:
    return {"pid": os.getpid(), "host": socket.gethostname(),
            "command": " ".join(["spheroid"] + sys.argv[1:])[:300],
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def acquire(folder: str | Path) -> FolderLock:
    """Lock ``folder`` for this process or refuse.

    Raises
    ------
    ConfigError
        Another process holds the lock (naming its pid and command), or the lock file
        cannot be created (naming the place and the reason).
    """
    folder = Path(folder)
    path = lock_path(folder)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(folder)!r}: cannot create {str(path.parent)!r}: "
                          f"{exc.strerror or exc}") from None
    for _ in range(20):
        if fcntl is not None:
            try:
                got = _try_flock(path)
            except OSError as exc:
                if not _flock_unsupported(exc):
                    _fail(folder, path, exc)
                got = "no-flock"
                try:  # the empty file _try_flock made: the O_EXCL lock creates its own
                    if path.stat().st_size == 0:
                        path.unlink()
                except OSError:
                    pass
            if got is False:
                raise _refuse(folder, _read_info(path))
            if got is None:
                continue
            if got != "no-flock":
                return FolderLock(folder, path, got, True)
        got = _try_exclusive(folder, path)
        if got is not None:
            return FolderLock(folder, path, got, False)
    raise ConfigError(f"--out {str(folder)!r}: could not take the lock {str(path)!r} "
                      "(it keeps changing hands); try again")


def _fail(folder: Path, path: Path, exc: OSError):
    raise ConfigError(f"--out {str(folder)!r}: cannot create the lock file {str(path)!r}: "
                      f"{exc.strerror or exc}") from None


def _flock_unsupported(exc: OSError) -> bool:
    import errno

    return exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)


def _try_flock(path: Path):
    """fd when locked, False when another process holds it, None to retry (the file
    was replaced between open and lock)."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return False
    except OSError:
        os.close(fd)
        raise
    try:
        same = os.fstat(fd).st_ino == os.stat(path).st_ino
    except FileNotFoundError:
        same = False
    if not same:  # the owner released (and removed) it between our open and lock
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, (json.dumps(_info()) + "\n").encode())
    return fd


def _try_exclusive(folder: Path, path: Path):
    """The ``O_EXCL`` lock file: fd when created, refuse when a live owner holds it,
    None after removing a stale one (retry)."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        info = _read_info(path)
        pid = info.get("pid")
        local = info.get("host") in (None, socket.gethostname())
        if isinstance(pid, int) and local and not _pid_alive(pid):
            try:
                os.unlink(path)  # stale: its owner is gone
            except OSError:
                pass
            return None
        if not info and time.time() - _mtime(path) > 60:
            try:
                os.unlink(path)  # an empty lock file of a writer that died while creating it
            except OSError:
                pass
            return None
        raise _refuse(folder, info) from None
    except OSError as exc:
        _fail(folder, path, exc)
    os.write(fd, (json.dumps(_info()) + "\n").encode())
    return fd


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return time.time()
