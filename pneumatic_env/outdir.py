"""Output folders that are checked before any compute and never overwritten by surprise.

:func:`prepare_output_dir` is called by a command before it computes anything: the folder
must be a folder and writable (a temporary file is written and removed), and a folder that
already holds files is refused unless the user asked to replace them (``--overwrite``,
which removes only the files the command itself writes) or the command may pick a fresh
folder (``auto_fresh``: ``<folder>_2``, ``<folder>_3``, ...; used for a command's default
folder, so running a documented command twice keeps both results).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from .exceptions import ConfigError

__all__ = ["prepare_output_dir"]


def prepare_output_dir(path: str | Path, overwrite: bool = False, outputs: Iterable[str] = (),
                       auto_fresh: bool = False, option: str = "--output",
                       echo: Callable[[str], None] | None = None) -> Path:
    """Check and create the output folder ``path``; return the folder to write (see the module).

    ``outputs``: names (files or folders) the command writes into it; ``--overwrite`` removes
    those and keeps anything else.  Raises :class:`ConfigError` naming the folder and the way out.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{option} {str(p)!r}: exists and is not a folder")
    if p.is_dir() and any(p.iterdir()):
        entries = sorted(q.name for q in p.iterdir())
        if overwrite:
            for name in outputs:
                target = p / name
                if target.is_dir():
                    shutil.rmtree(target)
                elif target.exists():
                    target.unlink()
        elif auto_fresh:
            k = 2
            while (p.parent / f"{p.name}_{k}").exists() and any((p.parent / f"{p.name}_{k}").iterdir()):
                k += 1
            fresh = p.parent / f"{p.name}_{k}"
            (echo or print)(f"{option} {p} already holds results ({', '.join(entries[:4])}); writing to {fresh} "
                            f"(pass {option} {p} --overwrite to replace them)")
            p = fresh
        else:
            raise ConfigError(f"{option} {str(p)!r}: the folder is not empty ({', '.join(entries[:5])}"
                              f"{', ...' if len(entries) > 5 else ''}); choose another folder or pass --overwrite "
                              "to replace this command's files in it")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ConfigError(f"{option} {str(p)!r}: not writable ({exc}); nothing was computed") from exc
    return p
