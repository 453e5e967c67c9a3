"""Where commands write: one rule for every output folder, names that stay names, atomic files.

Every command that writes a folder (``benchmark``, ``benchmark --task position``, ``sweep``,
``freqresp``, ``step``, ``distill``, ``train``, ``train --seeds``) calls
:func:`prepare_output_dir` before it computes anything; the commands that write one file
(``simulate``, ``tune``) call :func:`prepare_output_file`.  The rule:

* the folder must be a folder and writable (a temporary file is written and removed), checked
  before any compute, so a typo costs nothing;
* a folder that already holds files is refused, unless the user asked to replace them
  (``--overwrite``: replaces only the files the command itself writes, given as glob patterns,
  e.g. ``figures/fig*.png``; a user's ``notes.txt`` or ``figures/photo.jpg`` stay; the old
  files are moved aside and deleted when the command ends, put back if it fails), the
  command may pick a fresh folder (``auto_fresh``: ``<folder>_2``, ``<folder>_3``, ...; a
  command's default folder, so running a documented command twice keeps both results), or
  the caller has recognised its own resumable job there (``resume``);
* a lock (``.pneumatic-force.lock`` in the folder, an ``flock`` held until the process ends
  or :func:`release_output_dirs`) makes a second command started into the same folder fail
  at once ("another pneumatic-force command is writing into it") instead of mixing files.
  The kernel drops the lock when the process dies, so a killed run leaves no stale lock.
  (On a system without ``fcntl``, e.g. Windows, there is no lock.)

Every results file (JSON, CSV, YAML, Markdown, figures) is written by :func:`atomic_write`
(or its shorthands :func:`write_text`, :func:`write_json`, :func:`write_csv`,
:func:`save_figure`): a temporary file in the same folder, flushed and fsynced, renamed over
the target.  A kill or a full disk leaves the previous file intact; the failure is an
:class:`~pneumatic_env.exceptions.OutputError` naming the file ("no space left on device").

The commands name their output and its ``--overwrite`` with one helper,
:func:`add_output_arguments` (``-o``/``--output``, its older spelling, ``--overwrite``).

Paths chosen by a file's content (a training config's ``name``, a sweep's trial names, a
policy's env preset) are checked by :func:`check_name` (a name: no separator, no ``..``) and
:func:`check_relative_path` (below the working directory): only the command line may name
any folder.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import IO, Any

from .exceptions import ConfigError, OutputError

try:
    import fcntl
except ImportError:  # pragma: no cover (Windows)
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_NAME", "prepare_output_dir", "prepare_output_file", "release_output_dirs", "atomic_write",
           "write_text", "write_json", "write_csv", "save_figure", "check_name", "check_relative_path",
           "output_error", "set_aside_outputs",
           "commit_outputs", "rollback_outputs", "PREVIOUS", "add_output_arguments", "OVERWRITE_HELP"]

#: the lock file inside a locked output folder (never counted as content)
LOCK_NAME = ".pneumatic-force.lock"
#: where ``--overwrite`` moves the command's previous files until it has finished
PREVIOUS = ".pneumatic-force-previous"
#: resolved folder -> folder, with files set aside by ``--overwrite``
_ASIDE: dict[str, Path] = {}
#: our own transient files: the lock, write tests, temporary files of an atomic write
_OURS = re.compile(r"^(\.pneumatic-force\.lock|\.pneumatic-force-previous|\.write-test-.*|\..+\.tmp)$")
#: resolved folder -> the open lock file (kept open: the flock lives as long as the fd)
_HELD: dict[str, int] = {}
#: what ``--overwrite`` does for a command whose outputs :func:`prepare_output_dir` guards
OVERWRITE_HELP = "replace this command's files in a non-empty --output (other files are kept)"


def add_output_arguments(parser: Any, help: str, *, default: Any = None, dest: str = "out", old: str | None = "--out",
                         overwrite_help: str = OVERWRITE_HELP, **kwargs: Any) -> None:
    """Add ``-o``/``--output`` (and the older spelling ``old``) and ``--overwrite`` to an argparse parser.

    ``help``, ``default``, ``dest`` and further ``add_argument`` keywords (``metavar``, ``type``,
    ``required``) are the output's; ``overwrite_help`` says what ``--overwrite`` replaces.
    """
    names = ["-o", "--output", *([old] if old else [])]
    parser.add_argument(*names, dest=dest, default=default, help=help, **kwargs)
    parser.add_argument("--overwrite", action="store_true", help=overwrite_help)


# ---- names and paths chosen by a file ------------------------------------------------------
def check_name(name: Any, what: str = "name") -> str:
    """Return ``name`` if it is a plain name (a folder name, never a path); else ConfigError.

    Refused: an empty name, more than 120 characters, a path separator (slash or backslash), a
    drive colon, ``..``, a leading ``.`` and control characters.  So ``runs/<name>`` always
    stays a folder inside ``runs/``.
    """
    bad = (not isinstance(name, str) or not name.strip() or len(name) > 120 or ".." in name
           or name.startswith(".") or any(c in name for c in "/\\:") or any(ord(c) < 32 for c in name))
    if bad:
        raise ConfigError(f"{what}={name!r}: must be a plain name (no '/', '\\', ':' or '..', not starting with "
                          "'.'): it names a folder under runs/; to write elsewhere pass --output")
    return name


def check_relative_path(path: Any, what: str) -> Path:
    """Return ``path`` if it stays below the working directory (relative, no ``..``); else ConfigError.

    For an output folder a *file* chooses (a training config's ``output_dir``, a sweep's
    ``output``); the command line's ``--output`` may name any folder.
    """
    if not isinstance(path, str) or not path.strip():
        raise ConfigError(f"{what}={path!r}: must be a relative folder path")
    parts = [*PurePosixPath(path).parts, *PureWindowsPath(path).parts]
    if (PurePosixPath(path).is_absolute() or PureWindowsPath(path).drive or PureWindowsPath(path).root
            or ".." in parts or "\0" in path):
        raise ConfigError(f"{what}={path!r}: a folder chosen by a file must stay below the working directory "
                          "(relative, without '..'); to write elsewhere pass --output on the command line")
    return Path(path)


# ---- atomic writes -------------------------------------------------------------------------
def output_error(path: str | Path, exc: OSError) -> OutputError:
    """An :class:`OutputError` naming ``path`` and the cause (a full disk said plainly)."""
    if exc.errno == errno.ENOSPC:
        why = "no space left on device"
    elif exc.errno == errno.EDQUOT:
        why = "disk quota exceeded"
    else:
        why = exc.strerror or str(exc)
    return OutputError(f"{path}: cannot write it: {why}; the previous file (if any) is intact. Free space or "
                       "choose another --output, then run again")


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", newline: str | None = None) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success flush, fsync and rename it to ``path``.

    On an exception (or a kill) the temporary file is removed (or left as ``.<name>.*.tmp``,
    which :func:`prepare_output_dir` does not count as content) and ``path`` keeps its previous
    content.  An ``OSError`` while writing (a full disk) becomes :class:`OutputError`.
    Text modes write UTF-8.
    """
    target = Path(path)
    tmp = None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        kw: dict[str, Any] = {} if "b" in mode else {"encoding": "utf-8", "newline": newline}
        with os.fdopen(fd, mode, **kw) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise output_error(target, exc) from exc
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_write(path, "w") as f:
        f.write(text)
    return Path(path)


def write_json(path: str | Path, data: Any, indent: int | None = 2, default: Callable[[Any], Any] | None = float
               ) -> Path:
    """Write ``data`` as JSON (plus a newline) to ``path`` atomically."""
    return write_text(path, json.dumps(data, indent=indent, default=default) + "\n")


def write_csv(path: str | Path, rows: Iterable[Sequence[Any]], header: Sequence[str] | None = None) -> Path:
    """Write ``rows`` (after ``header``) as CSV to ``path`` atomically."""
    with atomic_write(path, "w", newline="") as f:
        w = csv.writer(f)
        if header is not None:
            w.writerow(header)
        w.writerows(rows)
    return Path(path)


def save_figure(fig: Any, path: str | Path, **kw: Any) -> Path:
    """``fig.savefig`` to ``path`` atomically (the format from the suffix)."""
    p = Path(path)
    with atomic_write(p, "wb") as f:
        fig.savefig(f, format=p.suffix.lstrip(".") or "png", **kw)
    return p


# ---- the lock ------------------------------------------------------------------------------
def _lock(p: Path, option: str) -> None:
    """Take the folder's lock for this process (see the module docstring); ConfigError if held."""
    key = str(p.resolve())
    if fcntl is None or key in _HELD:
        return
    fd = os.open(p / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        try:
            who = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "?"
        except OSError:
            who = "?"
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise ConfigError(f"{option} {str(p)!r}: another pneumatic-force command (process {who}) is writing "
                              "into this folder; wait for it to end or choose another folder") from exc
        raise ConfigError(f"{option} {str(p)!r}: cannot lock it ({exc})") from exc
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    _HELD[key] = fd


def release_output_dirs() -> None:
    """Release every output-folder lock this process holds (the CLI does at its end)."""
    while _HELD:
        _, fd = _HELD.popitem()
        with contextlib.suppress(OSError):
            os.close(fd)


# ---- the output folder ---------------------------------------------------------------------
def _content(p: Path) -> list[str]:
    return sorted(q.name for q in p.iterdir() if not _OURS.match(q.name))


def set_aside_outputs(p: Path, outputs: Iterable[str]) -> list[str]:
    """``--overwrite``: move the files matching ``outputs`` (globs relative to ``p``) aside.

    They go to ``p/.pneumatic-force-previous/`` (a rename: no disk space needed); emptied
    folders are removed.  :func:`commit_outputs` deletes them when the command has ended,
    :func:`rollback_outputs` puts back those not written again when it failed (a full disk),
    so an interrupted ``--overwrite`` loses nothing.  Returns the files moved.
    """
    aside = p / PREVIOUS
    if aside.exists():  # left by a command that could not finish its clean-up: superseded now
        shutil.rmtree(aside, ignore_errors=True)
    moved: list[str] = []
    parents: set[Path] = set()
    for pat in outputs:
        for q in sorted(p.glob(pat)):
            rel = q.relative_to(p)
            if PREVIOUS in rel.parts or not (q.is_file() or q.is_symlink()):
                if q.is_dir() and not any(q.iterdir()):
                    parents.add(q)
                continue
            dst = aside / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(q, dst)
            moved.append(str(rel))
            parents.update(a for a in q.parents if a != p and p in a.parents)
    for q in sorted(p.glob("**/.*.tmp")):  # temporaries of a killed write
        with contextlib.suppress(OSError):
            q.unlink()
    for d in sorted(parents, key=lambda a: -len(a.parts)):
        with contextlib.suppress(OSError):
            d.rmdir()  # only if empty: a user's file keeps its folder
    if moved:
        _ASIDE[str(p.resolve())] = p
    return moved


def commit_outputs() -> None:
    """Delete the files :func:`set_aside_outputs` moved aside (the command succeeded)."""
    while _ASIDE:
        _, p = _ASIDE.popitem()
        shutil.rmtree(p / PREVIOUS, ignore_errors=True)


def rollback_outputs() -> None:
    """Put back the set-aside files that were not written again (the command failed)."""
    while _ASIDE:
        _, p = _ASIDE.popitem()
        aside = p / PREVIOUS
        for f in sorted(q for q in aside.rglob("*") if q.is_file() or q.is_symlink()):
            target = p / f.relative_to(aside)
            if not target.exists():
                with contextlib.suppress(OSError):
                    target.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(f, target)
        shutil.rmtree(aside, ignore_errors=True)


def _writable(p: Path, option: str) -> None:
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ConfigError(f"{option} {str(p)!r}: not writable ({exc.strerror or exc}); nothing was computed") from exc


def prepare_output_dir(path: str | Path, overwrite: bool = False, outputs: Iterable[str] = (),
                       auto_fresh: bool = False, option: str = "--output",
                       echo: Callable[[str], None] | None = None, resume: bool = False) -> Path:
    """Check, create and lock the output folder ``path``; return the folder to write (see the module).

    ``outputs``: glob patterns (relative to the folder) of the files the command writes;
    ``--overwrite`` removes those and keeps anything else.  ``resume``: the caller found its
    own resumable job in the folder, so its content is not refused.  Raises
    :class:`ConfigError` naming the folder and the way out.
    """
    first = p = Path(path)
    outputs = tuple(outputs)
    k = 1
    while True:
        if p.exists() and not p.is_dir():
            raise ConfigError(f"{option} {str(p)!r}: exists and is not a folder")
        _writable(p, option)
        entries = _content(p)
        ok = not entries or resume or overwrite
        if ok:  # lock, then look again: a command that held the lock may have written meanwhile
            try:
                _lock(p, option)
            except ConfigError:
                if not auto_fresh:
                    raise
                ok, entries = False, ["(in use by another command)"]
            else:
                entries = _content(p)
                ok = not entries or resume or overwrite
        if ok:
            if overwrite and entries and not resume:
                removed = set_aside_outputs(p, outputs)
                if removed:
                    (echo or print)(f"{option} {p} --overwrite: removed this command's previous files "
                                    f"({', '.join(removed[:6])}{', ...' if len(removed) > 6 else ''})")
            if p != first:
                (echo or print)(f"{option} {first} already holds results; writing to {p} "
                                f"(pass {option} {first} --overwrite to replace them)")
            return p
        if not auto_fresh:
            raise ConfigError(f"{option} {str(p)!r}: the folder is not empty ({', '.join(entries[:5])}"
                              f"{', ...' if len(entries) > 5 else ''}); choose another folder or pass --overwrite "
                              "to replace this command's files in it")
        k += 1
        p = first.parent / f"{first.name}_{k}"


def prepare_output_file(path: str | Path, option: str = "--output") -> Path:
    """Check before any compute that the file ``path`` can be written (atomically, by rename).

    Its folder must exist and take a new file; ``path`` must not be a folder, nor an existing
    file without write permission (read-only or immutable).
    """
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ConfigError(f"{option} {str(p)!r}: is a folder; give a file name")
    if not parent.is_dir():
        raise ConfigError(f"{option} {str(p)!r}: its folder {str(parent)!r} "
                          f"{'is a file, not a folder' if parent.exists() else 'does not exist'}")
    if p.exists() and not os.access(p, os.W_OK):
        raise ConfigError(f"{option} {str(p)!r}: the file is not writable (read-only or immutable); nothing was "
                          "computed")
    try:
        fd, tmp = tempfile.mkstemp(dir=parent, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ConfigError(f"{option} {str(p)!r}: its folder is not writable ({exc.strerror or exc}); nothing "
                          "was computed") from exc
    return p
