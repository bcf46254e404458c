"""Reading the tables of ``docs/protocol.md``, the protocol's reference.

Struct layouts are the tables under a heading ``### Name (`type_name`, N bytes, alignment A)``
(the type name is absent for a struct that is only ever nested); every other table is keyed
by the first line of the paragraph or heading before it (e.g. ``Modes:``), or else by the
heading of its section.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

DOC = Path(__file__).resolve().parents[3] / "docs" / "protocol.md"

_STRUCT_HEADING = re.compile(r"^### (\w+) \((?:`(\w+)`, )?(\d+) bytes, alignment (\d+)\)$")


@dataclass
class Field:
    offset: int
    size: int
    type: str
    name: str


@dataclass
class Struct:
    name: str
    type_name: str | None
    size: int
    alignment: int
    fields: list[Field]


@dataclass
class Table:
    #: The heading or first paragraph line just before the table.
    caption: str
    #: The heading of the section the table is in.
    heading: str
    header: list[str]
    rows: list[list[str]]


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _unquote(cell: str) -> str:
    return cell.strip("`")


class ProtocolDoc:
    def __init__(self, path: Path = DOC) -> None:
        self.text = path.read_text(encoding="utf-8")
        self.tables = self._tables(self.text.splitlines())

    @staticmethod
    def _tables(lines: list[str]) -> list[Table]:
        tables: list[Table] = []
        caption, heading, paragraph_start = "", "", True
        i = 0
        while i < len(lines):
            line = lines[i]
            if line.startswith("|"):
                block = []
                while i < len(lines) and lines[i].startswith("|"):
                    block.append(_cells(lines[i]))
                    i += 1
                tables.append(Table(caption, heading, block[0], block[2:]))  # block[1]: |---|
                paragraph_start = True
                continue
            if not line.strip():
                paragraph_start = True
            elif line.startswith("#"):
                caption = heading = line.strip()
                paragraph_start = False
            elif paragraph_start:
                caption, paragraph_start = line.strip(), False
            i += 1
        return tables

    def structs(self) -> dict[str, Struct]:
        found = {}
        for table in self.tables:
            match = _STRUCT_HEADING.match(table.caption)
            if not match:
                continue
            name, type_name, size, alignment = match.groups()
            assert table.header[:4] == ["offset", "size", "type", "field"], table.header
            fields = [Field(int(r[0]), int(r[1]), r[2], _unquote(r[3])) for r in table.rows]
            found[name] = Struct(name, type_name, int(size), int(alignment), fields)
        return found

    def table(self, caption_start: str) -> Table:
        """The one table captioned so, else the one table of the section headed so."""
        matches = [t for t in self.tables if t.caption.startswith(caption_start)] or [
            t for t in self.tables if t.heading.startswith(caption_start)
        ]
        assert len(matches) == 1, f"{len(matches)} tables captioned {caption_start!r}"
        return matches[0]

    def codes(self, caption_start: str) -> dict[int, str]:
        """A ``value | name | meaning`` table as {value: name}."""
        table = self.table(caption_start)
        assert table.header[:2] == ["value", "name"], table.header
        return {int(r[0]): _unquote(r[1]) for r in table.rows}

    def limit(self, name: str) -> int:
        """A value of the QoS limits table (its first number)."""
        for row in self.table("### QoS limits").rows:
            if row[0] == name:
                return int(re.match(r"\d+", row[1]).group())
        raise KeyError(name)
