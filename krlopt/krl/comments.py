"""Comment lines of a KRL file: ;FOLD/;ENDFOLD pairs, inline-form metadata, ``;@krlopt`` flags.

Folds are comments to the controller and in real files cross DEF/IF boundaries, so they are
paired here with a stack instead of in the grammar. Only comment lines with no code before the
``;`` count (a fold marker after code is an ordinary comment).
"""

from __future__ import annotations

import re
from bisect import bisect_right
from dataclasses import dataclass

from ..errors import KrlDataError
from .model import Flag, InlineForm, Span

# One physical line: indentation, code (strings may hold ';'), optional comment.
_LINE = re.compile(r'^[ \t\f]*((?:[^\r\n;"]|"[^"\r\n]*")*?)[ \t]*(;[^\r\n]*)?(?:\r?\n|\Z)', re.M)
_FOLD = re.compile(r";[ \t]*FOLD\b", re.I)
_ENDFOLD = re.compile(r";[ \t]*ENDFOLD\b", re.I)
_FLAG = re.compile(r";[ \t]*@krlopt\b(.*)$", re.I)
_INLINE = re.compile(r";[ \t]*FOLD[ \t]+(.*?);?[ \t]*%\{(\w+)\}(.*)$", re.I)
_MOTION_TITLE = re.compile(r"(?:S?PTP|S?LIN|S?CIRC)(?:_REL)?\b", re.I)

FLAG_KEYS = {"duration", "start", "max_deviation", "skip", "slack"}
# plausible ranges of the numeric flag values: a PTP move of a few ms or of hours is a typo
FLAG_RANGES = {"duration": (0.05, 600.0, "seconds"), "max_deviation": (0.1, 10000.0, "mm"),
               "slack": (0.0, 600.0, "seconds")}


class LineTable:
    """Character offset <-> 1-based line for one text."""

    def __init__(self, text: str):
        self.text = text
        self.starts = [0] + [m.end() for m in re.finditer(r"\n", text)]

    def line_of(self, pos: int) -> int:
        return bisect_right(self.starts, pos)

    def line_start(self, line: int) -> int:
        return self.starts[line - 1]

    def line_end(self, line: int) -> int:
        """Offset just after line ``line``'s newline (or the end of the text)."""
        return self.starts[line] if line < len(self.starts) else len(self.text)

    def span(self, start: int, end: int) -> Span:
        line = self.line_of(start)
        return Span(start, end, line, self.line_of(max(end - 1, start)), start - self.starts[line - 1] + 1)

    def lines_span(self, first: int, last: int) -> Span:
        """Whole lines ``first..last`` from line start to after the newline."""
        return Span(self.line_start(first), self.line_end(last), first, last, 1)


@dataclass
class Fold:
    """A ;FOLD ... ;ENDFOLD pair; ``span`` covers both lines including the ENDFOLD newline."""

    span: Span
    inline_form: InlineForm | None

    def contains(self, line: int) -> bool:
        return self.span.line < line < self.span.end_line


@dataclass
class CommentScan:
    folds: list[Fold]
    flags: dict[int, Flag]  # line -> flag


def parse_inline_form(comment: str) -> InlineForm | None:
    """Metadata of a ``;FOLD <title>;%{PE}<metadata>`` line, or None for plain folds."""
    m = _INLINE.match(comment.strip())
    if not m:
        return None
    title, marker, metadata = m.group(1).strip(), m.group(2), m.group(3).strip()
    version = re.search(r"%R[ \t]*([\d.]+)", metadata)
    params: dict[str, str] = {}
    p = re.search(r"%P[ \t]*(.*)$", metadata)
    if p:
        for part in p.group(1).split(","):
            key, sep, val = part.partition(":")
            if sep and key.strip():
                params[key.strip()] = val.strip()
    words = title.split()
    point = params.get("2") or (words[1] if len(words) > 1 and _MOTION_TITLE.match(words[0]) else None)
    return InlineForm(title, marker, metadata, version.group(1) if version else None, point, params)


def parse_flag(body: str, span: Span, path, column: int = 1) -> Flag:
    """``;@krlopt key=value ...`` -> :class:`Flag`; unknown keys and bad values are KrlDataError
    at the column of the key=value word (``column``: where ``body`` starts on its line)."""
    options: dict[str, str] = {}
    for word_match in re.finditer(r"\S+", body):
        word = word_match.group(0)
        at = {"path": path, "line": span.line, "column": column + word_match.start()}
        key, sep, value = word.partition("=")
        key = key.strip().lower()
        if key not in FLAG_KEYS:
            raise KrlDataError(f"unknown ;@krlopt key {key!r} (known: {', '.join(sorted(FLAG_KEYS))})", **at)
        if key in options:
            raise KrlDataError(f";@krlopt {key} given twice: keep one", **at)
        if key in FLAG_RANGES:
            low, high, unit = FLAG_RANGES[key]
            try:
                number = float(value)
            except ValueError:
                number = float("nan")
            if not sep or not low <= number <= high:
                raise KrlDataError(f";@krlopt {key} must be a number from {low:g} to {high:g} ({unit}), "
                                   f"got {value!r}", **at)
        elif key == "start":
            if not re.fullmatch(r"[$A-Za-z_][\w$]*", value):
                raise KrlDataError(f";@krlopt start must name a point, got {value!r}", **at)
        elif key == "skip":
            if sep and value.lower() not in ("true", "false"):
                raise KrlDataError(f";@krlopt skip takes true/false, got {value!r}", **at)
            value = value.lower() if sep else "true"
        options[key] = value
    return Flag(options, span)


def _flag(body: str, span: Span, path, column: int) -> Flag:
    """The flag of a ``;@krlopt`` line; one that does not parse carries its error (the move it
    flags fails, the file's other moves go on)."""
    try:
        return parse_flag(body, span, path, column)
    except KrlDataError as exc:
        return Flag({}, span, error=exc)


def scan_comments(lines: LineTable, path) -> CommentScan:
    """Folds (paired) and flags of a text; unbalanced ENDFOLDs are ignored."""
    text = lines.text
    folds: list[Fold] = []
    flags: dict[int, Flag] = {}
    stack: list[tuple[int, str]] = []
    for m in _LINE.finditer(text):
        comment = m.group(2)
        if comment is None or m.group(1):
            if m.end() >= len(text):
                break
            continue
        line = lines.line_of(m.start())
        if _ENDFOLD.match(comment):
            if stack:
                first, first_text = stack.pop()
                folds.append(Fold(lines.lines_span(first, line), parse_inline_form(first_text)))
        elif _FOLD.match(comment):
            stack.append((line, comment))
        elif flag := _FLAG.match(comment):
            start = m.start(2)
            span = lines.span(start, start + len(comment.rstrip()))
            flags[line] = _flag(flag.group(1), span, path, span.column + flag.start(1))
        if m.end() >= len(text):
            break
    folds.sort(key=lambda f: f.span.start)
    return CommentScan(folds, flags)


def is_motion_form(fold: Fold) -> bool:
    """An inline form whose title starts with a motion keyword (``PTP P1 CONT ...``)."""
    return fold.inline_form is not None and bool(_MOTION_TITLE.match(fold.inline_form.title))
