"""Where a mistake in a model file is: ``ModelFileError`` (file, line, table, key) and the line
locator that maps a (table, index, key) of the parsed document back to a line of the text."""

from __future__ import annotations

import re
from typing import NoReturn


class ModelFileError(ValueError):
    """A mistake in a model file: ``path:line: table, key: reason``.

    Attributes: ``path``, ``line`` (1-based, or None), ``table`` (e.g. 'bearing'), ``index``
    (0-based position among the tables of that name, or None), ``key`` (or None), ``reason``.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str = "<string>",
        line: int | None = None,
        table: str | None = None,
        index: int | None = None,
        key: str | None = None,
    ) -> None:
        self.path, self.line, self.table, self.index, self.key = path, line, table, index, key
        self.reason = reason
        where = f"{path}:{line}" if line is not None else path
        what = ""
        if table is not None:
            what = f"[{table}]" if index is None else f"{_ordinal(index + 1)} [[{table}]]"
        if key is not None:
            what = f"{what}, key '{key}'" if what else f"key '{key}'"
        super().__init__(f"{where}: {what + ': ' if what else ''}{reason}")


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


_HEADER = re.compile(r"\s*(\[\[?)\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"""\s*("[^"]*"|'[^']*'|[A-Za-z0-9_\-]+)\s*[.=]""")


class Block:
    """A table header of the text (``kind``: 'table', 'array' or None for the top level) and the
    line of each of its keys."""

    def __init__(self, kind: str | None, name: str | None, line: int) -> None:
        self.kind, self.name, self.line = kind, name, line
        self.keys: dict[str, int] = {}


class _TooDeep(Exception):
    def __init__(self, line: int) -> None:
        self.line = line


def nesting_line(text: str, limit: int) -> int | None:
    """The first line where brackets nest deeper than ``limit`` (outside strings), or None."""
    try:
        _scan(text, depth_limit=limit)
    except _TooDeep as exc:
        return exc.line
    return None


def _scan(text: str, depth_limit: int | None = None) -> list[Block]:
    """Table headers and the line of each key, for a text that ``tomllib`` has accepted.

    Lines are split at LF only, as TOML counts them (``str.splitlines`` would also split at
    U+2028, U+2029, U+0085, form feeds, ... which TOML allows inside comments and strings).
    """
    blocks = [Block(None, None, 1)]
    depth, ml = 0, None  # bracket depth inside values; open multi-line string delimiter
    for lineno, line in enumerate(text.split("\n"), 1):
        if ml is None and depth == 0:
            h = _HEADER.match(line)
            if h:
                kind = "array" if h.group(1) == "[[" else "table"
                name = ".".join(p.strip().strip("\"'") for p in h.group(2).split("."))
                blocks.append(Block(kind, name, lineno))
                continue
            k = _KEY.match(line)
            if k:
                blocks[-1].keys.setdefault(k.group(1).strip("\"'"), lineno)
        i, n = 0, len(line)
        while i < n:
            if ml is not None:
                j = line.find(ml, i)
                while ml == '"""' and j > 0 and _escaped(line, j):
                    j = line.find(ml, j + 1)
                if j < 0:
                    break
                ml, i = None, j + 3
                continue
            c = line[i]
            if c == "#":
                break
            if line.startswith('"""', i) or line.startswith("'''", i):
                ml, i = line[i : i + 3], i + 3
                continue
            if c in "\"'":
                j = i + 1
                while j < n and (line[j] != c or (c == '"' and _escaped(line, j))):
                    j += 1
                i = j + 1
                continue
            if c in "[{":
                depth += 1
                if depth_limit is not None and depth > depth_limit:
                    raise _TooDeep(lineno)
            elif c in "]}":
                depth -= 1
            i += 1
    return blocks


def _escaped(line: str, j: int) -> bool:
    """Is line[j] preceded by an odd number of backslashes?"""
    k = j - 1
    while k >= 0 and line[k] == "\\":
        k -= 1
    return (j - 1 - k) % 2 == 1


class Locator:
    """Where a mistake is: turns (table, index, key) into a line of the text."""

    def __init__(self, text: str, path: str) -> None:
        self.path = path
        self.blocks = _scan(text)

    def block(self, table: str | None, index: int | None) -> Block | None:
        if table is None:
            return self.blocks[0]
        kind = "table" if index is None else "array"
        found = [b for b in self.blocks if b.kind == kind and b.name == table]
        k = 0 if index is None else index
        return found[k] if k < len(found) else None

    def line(self, table: str | None, index: int | None, key: str | None) -> int | None:
        if table is None and key is not None and key not in self.blocks[0].keys:
            for nb in self.blocks[1:]:  # an unknown table: its first header
                if nb.name == key or (nb.name or "").startswith(f"{key}."):
                    return nb.line
        b = self.block(table, index)
        if b is None:  # e.g. an inline array of tables: point at the top-level key
            return self.blocks[0].keys.get(table) if table else None
        if key is not None and key in b.keys:
            return b.keys[key]
        if key is not None and index is None:  # a sub-table header such as [model.extra]
            for nb in self.blocks:
                if nb.name == f"{table}.{key}" or (nb.name or "").startswith(f"{table}.{key}."):
                    return nb.line
        return b.line

    def fail(self, table: str | None, index: int | None, key: str | None, reason: str) -> NoReturn:
        raise ModelFileError(
            reason,
            path=self.path,
            line=self.line(table, index, key),
            table=table,
            index=index,
            key=key,
        )
