"""Reading the project's text files (presets, configs, replay CSVs, side files of a run) safely.

Every file the project reads as text is UTF-8 (a UTF-8 byte-order mark is accepted).  What
is not (a gzipped, UTF-16 or binary file, or bytes that are not UTF-8) is refused with a
:class:`~pneumatic_env.exceptions.ConfigError` naming the file and what it looks like,
instead of a ``UnicodeDecodeError`` traceback; so is a file that cannot be read at all.
:func:`read_json` does the same for the JSON side files (``summary.json``, ...), and
:func:`read_format_json` also checks a file's ``format`` (a policy file, a checkpoint's run state).
"""

from __future__ import annotations

import codecs
import json
import sys
from pathlib import Path
from typing import Any

import yaml

from .exceptions import ConfigError

__all__ = ["read_text", "read_json", "read_format_json", "read_yaml", "sniff_encoding", "BoundedLoader", "MAX_YAML_DEPTH",
           "MAX_YAML_NODES"]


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
        # UTF-16 without a byte-order mark: every other byte NUL, the others printable ASCII
        printable = set(range(32, 127)) | {9, 10, 13}
        for zeros, chars in ((head[1::2], head[0::2]), (head[0::2], head[1::2])):
            if len(head) >= 4 and zeros.count(0) > 0.9 * len(zeros) and \
                    sum(c in printable for c in chars) > 0.9 * len(chars):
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


def read_format_json(path: str | Path, fmt: str, what: str = "file", error: type[Exception] = ConfigError) -> dict:
    """The JSON mapping of ``path`` whose ``"format"`` is ``fmt`` (a file this project writes).

    Raises ``error`` (a ConfigError by default) naming the file when it is not readable UTF-8
    JSON (:func:`read_json`) or not a mapping of that format.
    """
    try:
        data = read_json(path, what)
    except ConfigError as exc:
        if issubclass(error, ConfigError):
            raise
        raise error(str(exc)) from exc
    if not isinstance(data, dict) or data.get("format") != fmt:
        found = data.get("format") if isinstance(data, dict) else None
        raise error(f"{what} {str(path)!r}: not a {fmt} file (format={found!r})")
    return data


# ---- YAML, bounded -------------------------------------------------------------------------
#: deepest nesting of a YAML document (the presets and configs need 4)
MAX_YAML_DEPTH = 50
#: most nodes of a document with its aliases expanded (a shipped preset has about 200)
MAX_YAML_NODES = 100_000


class BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with bounds: depth, expanded size (alias bombs), float-sized integers.

    A document nested deeper than :data:`MAX_YAML_DEPTH`, one whose aliases expand to more
    than :data:`MAX_YAML_NODES` nodes ("billion laughs"), or an integer beyond the largest
    float (every number here is a physical value, read as a float somewhere) raises
    :class:`~pneumatic_env.exceptions.ConfigError` naming the line, before anything walks it.
    """

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                mark = self.peek_event().start_mark
                raise ConfigError(f"line {mark.line + 1}: YAML nested deeper than {MAX_YAML_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self) -> Any:  # noqa: D102
        node = super().get_single_node()
        if node is not None:
            sizes: dict[int, int] = {}

            def size(n: Any) -> int:
                if id(n) in sizes:
                    return sizes[id(n)]
                sizes[id(n)] = 1  # a cycle (recursive alias) counts once here
                if isinstance(n, yaml.MappingNode):
                    s = 1 + sum(size(k) + size(v) for k, v in n.value)
                elif isinstance(n, yaml.SequenceNode):
                    s = 1 + sum(size(v) for v in n.value)
                else:
                    s = 1
                sizes[id(n)] = min(s, 10 * MAX_YAML_NODES)
                return sizes[id(n)]

            if size(node) > MAX_YAML_NODES:
                raise ConfigError(f"YAML expands to more than {MAX_YAML_NODES} nodes through its aliases "
                                  "(an alias bomb?); write the values out")
        return node

    def construct_yaml_int(self, node: Any) -> Any:  # noqa: D102
        try:
            value = super().construct_yaml_int(node)
        except ValueError as exc:  # more digits than Python converts
            raise ConfigError(f"line {node.start_mark.line + 1}: integer {node.value[:20]}... is too long") from exc
        if abs(value) > sys.float_info.max:
            raise ConfigError(f"line {node.start_mark.line + 1}: integer {node.value[:20]}... is too large for a "
                              f"float (max {sys.float_info.max:.3e})")
        return value


BoundedLoader.add_constructor("tag:yaml.org,2002:int", BoundedLoader.construct_yaml_int)


def read_yaml(path: str | Path, what: str = "file", loader: type[yaml.SafeLoader] = BoundedLoader) -> Any:
    """The YAML content of ``path`` (UTF-8, bounded: :class:`BoundedLoader`); ConfigError naming the file."""
    text = read_text(path, what)
    try:
        return yaml.load(text, Loader=loader)  # noqa: S506 (a SafeLoader subclass)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    except RecursionError as exc:
        raise ConfigError(f"{path}: YAML nested too deep") from exc
