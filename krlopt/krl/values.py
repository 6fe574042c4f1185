"""KRL literal values: aggregates ``{X 1,Y 2}``, numbers, strings, enums, booleans, bit strings.

Parsed with the aggregate rule of ``grammars/krl_common.lark`` (via ``krl_value.lark``).
Numbers written as integers become ``int``, others ``float``; ``#BASE`` stays the str
``"#BASE"``; ``'B1010'`` becomes the int 10, ``'H1F'`` 31; strings lose their quotes.
"""

from __future__ import annotations

from lark import Transformer, Tree
from lark.exceptions import UnexpectedInput

from ..errors import KrlSyntaxError
from .grammar import parser, syntax_error
from .model import Aggregate, Span

_VALUE_RULES = {"number", "string", "enum", "true", "false", "bits", "hex", "field"}


class ValueBuilder(Transformer):
    """Lark tree of the value rules -> Python values and :class:`Aggregate` records."""

    def __init__(self, line_offset: int = 0, char_offset: int = 0):
        super().__init__()
        self._line_offset = line_offset
        self._char_offset = char_offset

    def number(self, children):
        sign, num = children
        text = str(num)
        value = int(text) if text.isdigit() else float(text)
        return -value if sign is not None and str(sign) == "-" else value

    def string(self, children):
        return str(children[0])[1:-1]

    def enum(self, children):
        return str(children[0])

    def true(self, _children):
        return True

    def false(self, _children):
        return False

    def bits(self, children):
        digits = str(children[0])[2:-1]
        return int(digits, 2) if digits else 0

    def hex(self, children):
        digits = str(children[0])[2:-1]
        return int(digits, 16) if digits else 0

    def field(self, children):
        name, value = children
        return str(name).replace(" ", "").replace("\t", ""), value

    def start(self, children):
        return children[0]

    def __default__(self, data, children, meta):
        name = data.rsplit("__", 1)[-1]  # rules imported from krl_common get a namespace prefix
        if name != "aggregate":
            method = getattr(self, name, None) if name in _VALUE_RULES else None
            return method(children) if method is not None else Tree(data, children, meta)
        type_tok, *fields = children
        type_name = str(type_tok).rstrip(": \t").strip() if type_tok is not None else None
        pairs = dict(f for f in fields if f is not None)
        span = None
        if not meta.empty:
            span = Span(meta.start_pos + self._char_offset, meta.end_pos + self._char_offset,
                        meta.line + self._line_offset, meta.end_line + self._line_offset, meta.column)
        return Aggregate(pairs, type_name, span)


def split_top(text: str, sep: str = ",") -> list[str]:
    """Split KRL text at ``sep`` outside brackets, braces, parentheses and strings (motion
    arguments at ",", a geometric expression at ":")."""
    parts, depth, start, in_str = [], 0, 0, False
    for i, ch in enumerate(text):
        if ch == '"':
            in_str = not in_str
        elif in_str:
            continue
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


def parse_value(text: str, source: str = "<input>"):
    """One KRL literal (aggregate, number, string, enum, bool, bits) -> Python value.

    Raises :class:`KrlSyntaxError` with line/column and a caret line.
    """
    try:
        tree = parser("krl_value").parse(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, text, source, "value") from None
    return ValueBuilder().transform(tree)


def parse_aggregate(text: str, source: str = "<input>") -> Aggregate:
    """A KRL aggregate like ``{A1 -53.8,A2 -70.34,...}`` or ``{E6POS: X 1,...}``.

    ``source`` names the input in errors (a file path, ``"option --start"``).
    """
    value = parse_value(text, source)
    if not isinstance(value, Aggregate):
        raise KrlSyntaxError(f"expected an aggregate {{...}}, got {text.strip()!r}", path=source,
                             line=1, column=1, context=text.splitlines()[0] + "\n^" if text else None)
    return value


__all__ = ["parse_aggregate", "parse_value", "split_top", "ValueBuilder"]
