"""Output folders of the commands: checked before any computation, never overwritten
silently, never left half-written.

:func:`prepare_output` is called by every command that writes a folder (``--out``),
after its configuration has been read and before anything is computed:

* an existing *file*, or a place where no folder can be created or written, is refused
  (:class:`~spheroid.ConfigError` naming the path and the reason);
* a new or empty folder is created and marked with a small ``.spheroid`` file that
  records the command (``kind``) and the version that made it;
* a folder holding results of the same command is resumed when the command is
  resumable (``fit``, ``sweep``, ``infer``, ``reproduce``, ``sensitivity``, ``design``:
  finished work is reused) and
  refused otherwise, unless ``--overwrite`` is given, which first deletes those results;
* a folder holding results of another command, or files spheroid did not write, is
  refused. ``--overwrite`` replaces results of another spheroid command, but never
  deletes a folder that has no ``.spheroid`` marker (it may hold the user's own files).

One command at a time: the folder is locked (:mod:`._lock`) before it is looked at and
until the command ends, so a second command given the same folder while the first runs
is refused and touches nothing. A resumable command given a ``fingerprint`` (a
description of its configuration, :mod:`._guard`) stores it in the marker and resumes
only a folder made with the same one; for another configuration it refuses, naming what
differs (``--overwrite`` replaces the results).

Used as a context manager, the folder is removed again when the command fails in a
folder it created (or cleared with ``--overwrite``), so a failed command leaves no
partial results. A resumable command removes it only for a
:class:`~spheroid.SpheroidError` (refused input, a search in which every point failed);
when it is interrupted (Ctrl-C), runs out of disk or hits a bug it keeps the folder, so
that running the same command again resumes::

    with prepare_output(args.out, overwrite=args.overwrite, kind="fit") as out:
        run_fit(config, out.path)
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import ConfigError, SpheroidError
from ._lock import INSIDE, FolderLock

__all__ = ["prepare_output", "OutputFolder", "MARKER", "RESUMABLE", "folder_kind",
           "write_marker", "read_fingerprint"]

#: name of the marker file in every output folder
MARKER = ".spheroid"
#: commands that resume into their own folder instead of refusing it
RESUMABLE = frozenset({"fit", "sweep", "infer", "reproduce", "compare-laws", "sensitivity",
                       "design"})


@dataclass
class OutputFolder:
    """An output folder accepted by :func:`prepare_output`.

    Attributes
    ----------
    path : Path
    kind : str
        The command writing it.
    fresh : bool
        True when this command created (or, with ``--overwrite``, emptied) the folder:
        on failure it is removed again.
    resumed : bool
        True when the folder holds earlier results of the same resumable command.
    """

    path: Path
    kind: str
    fresh: bool
    resumed: bool = False
    lock: FolderLock | None = None

    def __enter__(self) -> OutputFolder:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
                from ._guard import note_interrupt

                kept = self.path.is_dir() and any(p.name not in (MARKER, INSIDE)
                                                  for p in self.path.iterdir())
                if self.kind in RESUMABLE and kept:
                    note_interrupt(f"the finished work is kept in {str(self.path)!r}; run "
                                   "the same command again to resume")
                elif self.fresh or not kept:
                    note_interrupt(f"nothing was written to {str(self.path)!r}")
            if exc_type is None or not self.fresh:
                return False
            if self.kind in RESUMABLE and not issubclass(exc_type, SpheroidError):
                # interrupted, a full disk, a bug: keep what was finished, the same command
                # resumes; a refused input or a failed search leaves nothing
                return False
            self.discard()
            return False
        finally:
            self.release()

    def release(self) -> None:
        """Free the folder's lock (the end of the command)."""
        if self.lock is not None:
            self.lock.release()
            self.lock = None

    def discard(self) -> None:
        """Remove the folder (only one this command made fresh)."""
        if self.fresh and self.path.is_dir():
            shutil.rmtree(self.path, ignore_errors=True)


#: files by which a folder written before the marker existed is recognised
_LEGACY = (("comparison.md", "compare-laws"), ("evaluations.jsonl", "fit"),
           ("index.json", "reproduce"),
           ("equilibrium.json", "equilibrium"), ("phase.nc", "equilibrium"),
           ("solution.nc", "run"))


def folder_kind(path: str | Path) -> str | None:
    """The command that wrote ``path``: from its marker; for a folder written before
    markers existed, from its files (a sweep store's format attribute, a fit's
    ``evaluations.jsonl``, ...); None for a folder spheroid did not write."""
    path = Path(path)
    marker = path / MARKER
    if marker.is_file():
        try:
            return str(json.loads(marker.read_text()).get("kind")) or None
        except (OSError, ValueError, AttributeError):
            return "unknown"
    for name in ("zarr.json", ".zattrs"):
        f = path / name
        if f.is_file():
            try:
                text = f.read_text()
            except OSError:
                continue
            if "spheroid-sweep" in text:
                return "sweep"
    for name, kind in _LEGACY:
        if (path / name).is_file() and (kind != "run" or (path / "summary.json").is_file()):
            return kind
    return None


def write_marker(path: str | Path, kind: str, fingerprint: dict | None = None) -> None:
    """Write the ``.spheroid`` marker of a ``kind`` folder (with the configuration's
    ``fingerprint`` when given)."""
    from ..core.version import __version__

    record = {"kind": kind, "spheroid_version": __version__}
    if fingerprint is not None:
        record["fingerprint"] = fingerprint
    Path(path, MARKER).write_text(json.dumps(record, indent=1) + "\n")


def read_fingerprint(path: str | Path) -> dict | None:
    """The configuration fingerprint stored in a folder's marker (None if absent)."""
    try:
        fp = json.loads(Path(path, MARKER).read_text()).get("fingerprint")
    except (OSError, ValueError, AttributeError):
        return None
    return fp if isinstance(fp, dict) else None


def _fail(path: Path, why: str) -> ConfigError:
    return ConfigError(f"--out {str(path)!r}: {why}")


def _clear(path: Path) -> None:
    for child in path.iterdir():
        if child.name == INSIDE:  # the lock this command holds
            continue
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def prepare_output(path: str | Path, *, overwrite: bool = False, kind: str,
                   create: bool = True, fingerprint: dict | None = None) -> OutputFolder:
    """Check (and create) the output folder of a ``kind`` command before it computes.

    Parameters
    ----------
    path : path
        The ``--out`` folder.
    overwrite : bool
        Replace earlier results of spheroid in ``path`` (``--overwrite``).
    kind : str
        The command: ``"run"``, ``"equilibrium"``, ``"fit"``, ``"sweep"``, ...
    create : bool
        Create and mark a new folder now (default). ``False`` only checks that it can be
        created; the command creates it itself (a sweep store is built atomically) and
        calls :func:`write_marker`.
    fingerprint : dict, optional
        What decides the results of a resumable command (:mod:`._guard`): stored in the
        marker; an existing folder is resumed only when its stored fingerprint is equal.

    Returns
    -------
    OutputFolder

    Raises
    ------
    ConfigError
        An existing file, an unwritable place, a folder of another command or with
        files spheroid did not write, earlier results without ``overwrite`` (for a
        command that does not resume, or of another configuration), or a folder another
        command is writing now.
    """
    from ._lock import acquire

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise _fail(path, "is an existing file; give a folder (it is created if missing)")
    if not path.exists():  # the nearest existing ancestor must be a writable folder
        parent = path.parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if not parent.is_dir():
            raise _fail(path, f"{str(parent)!r} is a file, so no folder can be made there")
        if not os.access(parent, os.W_OK | os.X_OK) and not path.parent.is_dir():
            raise _fail(path, f"cannot create it: {str(parent)!r} is not writable")
    lock = acquire(path)
    try:
        folder = _prepare(path, overwrite, kind, create, fingerprint)
    except BaseException:
        lock.release()
        raise
    folder.lock = lock
    return folder


def _prepare(path: Path, overwrite: bool, kind: str, create: bool,
             fingerprint: dict | None) -> OutputFolder:
    if path.exists() and not path.is_dir():
        raise _fail(path, "is an existing file; give a folder (it is created if missing)")
    if path.is_dir():
        entries = [p for p in path.iterdir() if p.name not in (MARKER, INSIDE)]
        found = folder_kind(path)
        if not os.access(path, os.W_OK | os.X_OK):
            raise _fail(path, "the folder is not writable")
        if not entries and found in (None, kind):
            if create:
                write_marker(path, kind, fingerprint)
            return OutputFolder(path, kind, fresh=found is None)
        if found is None:
            raise _fail(path, "the folder is not empty and was not written by spheroid (no "
                        f"{MARKER} marker); give a new or empty folder (--overwrite never "
                        "deletes files spheroid did not write)")
        if found == kind and kind in RESUMABLE and not overwrite:
            if fingerprint is not None:
                _check_same_config(path, kind, fingerprint)
            return OutputFolder(path, kind, fresh=False, resumed=True)
        if not overwrite:
            if found == kind:
                raise _fail(path, f"holds the results of an earlier `spheroid {kind}`; give "
                            "--overwrite to replace them, or another --out folder")
            raise _fail(path, f"holds the results of `spheroid {found}`, not of `spheroid "
                        f"{kind}`; give another --out folder (or --overwrite to replace "
                        "them)")
        try:
            _clear(path)
            if create:
                write_marker(path, kind, fingerprint)
        except OSError as exc:
            raise _fail(path, f"cannot replace the earlier results: {exc.strerror or exc}"
                        ) from None
        return OutputFolder(path, kind, fresh=True)
    # a new folder: its nearest existing ancestor must be a writable folder
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise _fail(path, f"{str(parent)!r} is a file, so no folder can be made there")
    if not create:
        if not os.access(parent, os.W_OK | os.X_OK):
            raise _fail(path, f"cannot create it: {str(parent)!r} is not writable")
        return OutputFolder(path, kind, fresh=True)
    try:
        path.mkdir(parents=True)
        write_marker(path, kind, fingerprint)
    except OSError as exc:
        shutil.rmtree(path, ignore_errors=True) if path.is_dir() else None
        raise _fail(path, f"cannot create the folder: {exc.strerror or exc}") from None
    return OutputFolder(path, kind, fresh=True)


def _check_same_config(path: Path, kind: str, fingerprint: dict) -> None:
    """Refuse to resume ``path`` unless it was made with the same configuration."""
    from ._guard import differences

    old = read_fingerprint(path)
    if old is None:
        raise _fail(path, f"holds results of `spheroid {kind}` without a record of their "
                    "configuration (an older spheroid), so resuming could mix two "
                    "configurations; give --overwrite to replace them, or another --out "
                    "folder")
    if old != fingerprint:
        raise _fail(path, f"holds the results of `spheroid {kind}` with another "
                    f"configuration ({differences(old, fingerprint)}); a folder resumes "
                    "only the same configuration: give --overwrite to replace them, or "
                    "another --out folder")
