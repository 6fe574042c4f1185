"""Reading the CSV files a plant hands over (inventories, krlopt reports) the way Excel writes them.

Accepted: ``,``, ``;`` or tab separators (sniffed from the header line), UTF-8 with or without
BOM (cp1252 as a fallback, which is what German Excel writes as "CSV"), CRLF or LF. In ``;``
and tab separated files a decimal comma is accepted (``2,5``; ``1.234,5`` with ``.`` as the
thousands separator); in ``,`` separated files numbers use a decimal point.

Every row keeps the physical line number where it starts in the file (the header is line 1),
so errors read ``file:line: ...``.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

from krlopt.errors import KrlDataError, KrlEncodingError

SEPARATORS = (";", ",", "\t")
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_SPACES = str.maketrans("", "", " \u00a0\u202f'")


@dataclass
class Table:
    """A CSV file as text cells: ``rows[i][column]`` is the stripped cell, ``lines[i]`` its line."""

    path: Path
    columns: list[str]
    rows: list[dict[str, str]]
    lines: list[int]
    separator: str
    header_line: int = 1

    @property
    def decimal_comma(self) -> bool:
        return self.separator != ","

    def error(self, message: str, line: int | None = None) -> KrlDataError:
        return KrlDataError(message, path=self.path, line=line)

    def require(self, columns) -> None:
        """Raise naming the header line when any of ``columns`` is missing."""
        missing = [c for c in columns if c not in self.columns]
        if missing:
            raise self.error(
                f"missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                f"(the header has: {', '.join(self.columns) or 'nothing'})", line=self.header_line)

    def number(self, index: int, column: str, *, default: float | None = None) -> float:
        """Cell ``column`` of row ``index`` as a finite float; errors name file, line and column."""
        text = self.rows[index].get(column, "")
        if text == "":
            if default is not None:
                return default
            raise self.error(f"{column} is empty", self.lines[index])
        try:
            return parse_number(text, decimal_comma=self.decimal_comma)
        except ValueError:
            raise self.error(f"{column} {text!r} is not a number", self.lines[index]) from None


def parse_number(text: str, *, decimal_comma: bool = False) -> float:
    """``"2400"``, ``"0.9"``, ``"1e3"``; with ``decimal_comma`` also ``"0,9"``, ``"1.234,5"``.

    Raises ValueError for anything else, including ``nan`` and ``inf``.
    """
    s = text.strip().translate(_SPACES)
    if decimal_comma and "," in s:
        s = s.replace(".", "").replace(",", ".")
    if not _NUMBER.fullmatch(s):
        raise ValueError(text)
    value = float(s)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def normalise_header(name: str) -> str:
    """``" Robot ID "`` -> ``"robot_id"``: case, blanks and hyphens do not matter in headers."""
    return re.sub(r"[\s\-]+", "_", name.strip().lstrip("\ufeff").strip()).lower()


def _decode(path: Path, data: bytes) -> str:
    for encoding in ("utf-8-sig", "cp1252"):
        try:
            return data.decode(encoding)
        except UnicodeDecodeError:
            continue
    if b"\x00" in data:
        raise KrlEncodingError("binary file, not a CSV table", path=path)
    return data.decode("latin-1")


def _sniff(header_line: str) -> str:
    """The separator that occurs most often in the header line outside quotes (``,`` if none)."""
    outside = re.sub(r'"[^"]*"', "", header_line)
    counts = {sep: outside.count(sep) for sep in SEPARATORS}
    best = max(SEPARATORS, key=lambda sep: counts[sep])
    return best if counts[best] else ","


def read_table(path: Path | str) -> Table:
    """Read a CSV file into a :class:`Table`; raises KrlDataError for an empty or ragged file."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise KrlDataError(f"cannot read: {exc.strerror or exc}", path=path) from None
    if b"\x00" in data:
        raise KrlEncodingError("binary file, not a CSV table", path=path)
    text = _decode(path, data)
    lines = text.splitlines()
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise KrlDataError("empty file (no header line)", path=path)
    separator = _sniff(lines[first])
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=separator)
    header: list[str] | None = None
    header_line = 0
    rows: list[dict[str, str]] = []
    row_lines: list[int] = []
    end = 0  # physical line where the previous record ended
    try:
        for record in reader:
            start, end = end + 1, reader.line_num
            cells = [cell.strip() for cell in record]
            if not any(cells):
                continue
            if header is None:
                header, header_line = [normalise_header(c) for c in cells], start
                while header and header[-1] == "":
                    header.pop()
                _check_header(path, header, start)
                continue
            extra = cells[len(header):]
            if any(extra):
                raise KrlDataError(f"{len(cells)} fields, the header has {len(header)}", path=path,
                                   line=start)
            cells += [""] * (len(header) - len(cells))
            rows.append(dict(zip(header, cells, strict=False)))
            row_lines.append(start)
    except csv.Error as exc:
        raise KrlDataError(f"not a readable CSV table: {exc}", path=path, line=end + 1) from None
    return Table(path, header or [], rows, row_lines, separator, header_line or 1)


def _check_header(path: Path, header: list[str], line: int) -> None:
    seen: set[str] = set()
    for name in header:
        if name == "":
            raise KrlDataError("a header cell is empty", path=path, line=line)
        if name in seen:
            raise KrlDataError(f"column {name} appears twice in the header", path=path, line=line)
        seen.add(name)
