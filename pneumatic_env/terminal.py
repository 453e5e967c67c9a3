"""Fit the text tables of the command line into a terminal of 100 columns.

:func:`fit_width` takes the printed text of a command (tables made of columns separated by at
least two spaces, and prose) and returns it with every table wider than ``width`` split into
column groups that fit, each group repeating the table's first column (the row's name), and
every longer prose line wrapped.  Nothing is dropped or reordered within a row.
"""

from __future__ import annotations

import textwrap

__all__ = ["fit_width", "WIDTH"]

#: the terminal width the tables are fitted to [characters]
WIDTH = 100


def _columns(lines: list[str]) -> list[tuple[int, int]]:
    """(start, end) spans of the columns: runs of characters between gutters of >= 2 spaces in every line."""
    n = max(len(ln) for ln in lines)
    blank = [all(i >= len(ln) or ln[i] == " " for ln in lines) for i in range(n)]
    spans, start, i = [], None, 0
    while i < n:
        if not blank[i]:
            if start is None:
                start = i
            i += 1
            continue
        j = i
        while j < n and blank[j]:
            j += 1
        if start is not None and (j - i >= 2 or j == n):
            spans.append((start, i))
            start = None
        i = j
    if start is not None:
        spans.append((start, n))
    return spans


def _split_table(lines: list[str], width: int) -> list[str] | None:
    spans = _columns(lines)
    if len(spans) < 3:
        return None
    first, rest = spans[0], spans[1:]
    groups: list[list[tuple[int, int]]] = []
    cur: list[tuple[int, int]] = []
    used = first[1] - first[0]
    for sp in rest:
        w = 2 + sp[1] - sp[0]
        if cur and used + w > width:
            groups.append(cur)
            cur, used = [], first[1] - first[0]
        cur.append(sp)
        used += w
    groups.append(cur)
    if len(groups) == 1:
        return None
    out: list[str] = []
    for k, grp in enumerate(groups):
        if k:
            out.append("")
        for ln in lines:
            padded = ln.ljust(spans[-1][1])
            out.append("  ".join([padded[first[0]:first[1]]] + [padded[a:b] for a, b in grp]).rstrip())
    return out


def fit_width(text: str, width: int = WIDTH) -> str:
    """``text`` with its tables split into column groups and its prose wrapped to ``width`` columns."""
    paragraphs: list[list[str]] = [[]]
    for ln in text.splitlines():
        if ln.strip():
            paragraphs[-1].append(ln)
        else:
            paragraphs.append([])
    out: list[str] = []
    for k, para in enumerate(paragraphs):
        if k:
            out.append("")
        if not para:
            continue
        if max(len(ln) for ln in para) <= width:
            out.extend(para)
            continue
        # the table: the lines from the first one with a two-space gutter on (a title above stays prose)
        k0 = next((i for i, ln in enumerate(para) if "  " in ln.strip()), len(para))
        table = _split_table(para[k0:], width) if len(para) - k0 >= 2 else None
        if table is not None:
            out.extend(_wrap(para[:k0], width))
            out.extend(table)
            continue
        out.extend(_wrap(para, width))
    return "\n".join(out)


def _wrap(lines: list[str], width: int) -> list[str]:
    out: list[str] = []
    for ln in lines:
        if len(ln) <= width:
            out.append(ln)
        else:
            indent = ln[:len(ln) - len(ln.lstrip())]
            out.extend(textwrap.wrap(ln, width, initial_indent="", subsequent_indent=indent + "  ",
                                     break_on_hyphens=False) or [ln])
    return out
