"""Reading the project's text files (presets, configs, replay CSVs, side files of a run) safely.

Every file the project reads as text is UTF-8 (a UTF-8 byte-order mark is accepted).  What
is not (a gzipped, UTF-16 or binary file, or bytes that are not UTF-8) is refused with a
:class:`~pneumatic_env.exceptions.ConfigError` naming the file and what it looks like,
instead of a ``UnicodeDecodeError`` traceback; so is a file that cannot be read at all.
:func:`read_json` does the same for the JSON side files (``summary.json``, ...).
"""

from __future__ import annotations

import codecs
import json
from pathlib import Path
from typing import Any

from .exceptions import ConfigError

__all__ = ["read_text", "read_json", "sniff_encoding"]


def sniff_encoding(data: bytes) -> str | None:
    """What a non-UTF-8 file looks like (``"gzip"``, ``"UTF-16"``, ...), or None if it may be text."""
    if data[:2] == b"\x1f\x8b":
        return "gzip-compressed"
    if data[:4] in (codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE):
        return "UTF-32"
    if data[:2] in (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE):
        return "UTF-16"
    if data[:4] == b"PK\x03\x04":
        return "a zip archive"
    head = data[:4096]
    if head.count(b"\x00") > 0:
        # UTF-16 without a byte-order mark: every other byte NUL for ASCII text
        if len(head) >= 4 and (head[1::2].count(0) > 0.4 * len(head[1::2]) or head[0::2].count(0) > 0.4 * len(head[0::2])):
            return "UTF-16 (no byte-order mark)"
        return "binary"
    return None


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of ``path``; a ConfigError naming the file and its encoding otherwise."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except IsADirectoryError as exc:
        raise ConfigError(f"{what} {str(p)!r}: is a folder, not a file") from exc
    except OSError as exc:
        raise ConfigError(f"{what} {str(p)!r}: cannot be read ({exc.strerror or exc})") from exc
    kind = sniff_encoding(data)
    if kind is not None:
        hint = " (decompress it first)" if kind.startswith("gzip") or kind.startswith("a zip") else \
            " (save it as UTF-8)" if kind.startswith("UTF") else ""
        raise ConfigError(f"{what} {str(p)!r}: not a UTF-8 text file: it looks {kind}{hint}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {str(p)!r}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}; "
                          "perhaps Latin-1 or Windows-1252: save it as UTF-8)") from exc
    return text[1:] if text.startswith("\ufeff") else text


def read_json(path: str | Path, what: str = "file") -> Any:
    """The JSON content of ``path``; a ConfigError naming the file if it is not readable JSON."""
    text = read_text(path, what)
    try:
        return json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ConfigError(f"{what} {str(path)!r}: not valid JSON ({exc})") from exc
