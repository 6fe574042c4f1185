"""A fast path for the commonest ``.dat`` line: ``DECL E6POS XP1={X 1.0,Y 2,...,S 6,T 27}``.

Most of a pendant-written ``.dat`` is one flat point/FDAT/PDAT/LDAT declaration per line, and
building Lark trees with positions for their many small tokens dominated parse time. Lines that
match the strict pattern below (a subset of ``grammars/krl_dat.lark``: one declaration of a
built-in structure type, a flat aggregate of numbers, strings, enums, booleans and bit
strings) are turned into :class:`Declaration` records here and blanked (same length, newlines
kept) in the text Lark parses, so every other line keeps its position and its error messages.
``tests/robustness/test_fastdat.py`` checks the records equal the grammar's on the whole corpus.
"""

from __future__ import annotations

import re

from .model import Aggregate, Declaration

_NAME = r"[$A-Za-z_][\w$]*"
_VALUE = (r'[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|"[^"\r\n]*"|#[$A-Za-z_][\w$]*'
          r"|'[Bb][01]*'|'[Hh][0-9A-Fa-f]*'|(?i:TRUE|FALSE)\b")
_FIELD = rf"{_NAME}(?:\[[ \t]*\])?[ \t]+(?:{_VALUE})"
_LINE = re.compile(
    rf"^(?P<indent>[ \t]*)(?P<decl>(?P<mods>(?i:DECL[ \t]+)(?i:GLOBAL[ \t]+)?)?"
    rf"(?P<type>(?i:E6POS|E6AXIS|POS|AXIS|FRAME|FDAT|PDAT|LDAT))[ \t]+(?P<name>{_NAME})[ \t]*=[ \t]*"
    rf"(?P<agg>\{{[ \t]*(?:{_FIELD}(?:[ \t]*,[ \t]*{_FIELD})*)?[ \t]*\}}))"
    r"[ \t]*(?:;[^\r\n]*)?(?=\r?\n|\Z)",
    re.M,
)
_FIELDS = re.compile(rf"({_NAME}(?:\[[ \t]*\])?)[ \t]+({_VALUE})")
_KEYWORDS = {"DECL", "GLOBAL", "CONST", "TRUE", "FALSE", "DEFDAT", "ENDDAT", "STRUC", "ENUM", "SIGNAL",
             "EXT", "EXTFCT", "EXTP", "EXTFCTP", "INT", "REAL", "BOOL", "CHAR", "E6POS", "E6AXIS", "POS",
             "AXIS", "FRAME", "FDAT", "PDAT", "LDAT"}


def _value(text: str):
    """The Python value of one literal, as :class:`~krlopt.krl.values.ValueBuilder` gives it."""
    first = text[0]
    if first == '"':
        return text[1:-1]
    if first == "#":
        return text
    if first == "'":
        digits = text[2:-1]
        return int(digits, 2 if text[1] in "Bb" else 16) if digits else 0
    upper = text.upper()
    if upper == "TRUE":
        return True
    if upper == "FALSE":
        return False
    sign, num = (text[0], text[1:]) if first in "+-" else ("", text)
    value = int(num) if num.isdigit() else float(num)
    return -value if sign == "-" else value


def fast_declarations(text: str, lines) -> tuple[list[Declaration], str]:
    """(records of the lines taken, ``text`` with those lines blanked) for a ``.dat`` text.

    ``lines`` is the text's :class:`~krlopt.krl.comments.LineTable`.
    """
    decls: list[Declaration] = []
    pieces: list[str] = []
    last = 0
    for m in _LINE.finditer(text):
        fields_text = m.group("agg")[1:-1]
        if m.group("name").upper() in _KEYWORDS:
            continue
        pairs = _FIELDS.findall(fields_text)
        if any(k.upper() in ("TRUE", "FALSE") for k, _ in pairs):
            continue
        start, end = m.start("decl"), m.end("decl")
        agg_start, agg_end = m.start("agg"), m.end("agg")
        agg_span = lines.span(agg_start, agg_end)
        fields = {k.replace(" ", "").replace("\t", ""): _value(v) for k, v in pairs}
        mods = (m.group("mods") or "").upper()
        decls.append(Declaration(
            m.group("name"), m.group("type").upper(), Aggregate(fields, None, agg_span),
            text[start:end], lines.span(start, end), is_global="GLOBAL" in mods, is_const=False,
        ))
        pieces.append(text[last:m.start()])
        pieces.append(" " * (m.end() - m.start()))
        last = m.end()
    pieces.append(text[last:])
    return decls, "".join(pieces)
