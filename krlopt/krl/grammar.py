"""Loading the Lark grammars (once per process) and turning Lark errors into KrlSyntaxError."""

from __future__ import annotations

from functools import cache

from lark import Lark
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ..errors import KrlSyntaxError
from ..resources import grammar_path


@cache
def parser(name: str) -> Lark:
    """The LALR parser of ``grammars/<name>.lark`` (``krl_src``, ``krl_dat``, ``krl_value``)."""
    return Lark.open(
        str(grammar_path(f"{name}.lark")),
        parser="lalr",
        lexer="contextual",
        propagate_positions=True,
        maybe_placeholders=True,
        cache=False,
    )


def caret_context(text: str, line: int, column: int) -> str:
    """The 1-based ``line`` of ``text`` and a caret under ``column``."""
    lines = text.splitlines() or [""]
    line = min(max(line, 1), len(lines))
    src_line = lines[line - 1].replace("\t", " ")
    return f"{src_line}\n{' ' * max(column - 1, 0)}^"


def syntax_error(exc: UnexpectedInput, text: str, source, what: str = "KRL") -> KrlSyntaxError:
    """A located :class:`KrlSyntaxError` for a Lark parse error in ``text``."""
    line, column = getattr(exc, "line", -1), getattr(exc, "column", -1)
    if isinstance(exc, UnexpectedEOF) or line is None or line < 1:
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        message = f"unexpected end of {what}"
    elif isinstance(exc, UnexpectedCharacters):
        message = f"unexpected character {text[exc.pos_in_stream]!r} in {what}"
    elif isinstance(exc, UnexpectedToken):
        tok = exc.token
        shown = "end of input" if tok.type == "$END" else repr(str(tok).strip() or str(tok))
        expected = sorted(exc.expected)[:8]
        message = f"unexpected {shown} in {what}" + (f" (expected {', '.join(expected)})" if expected else "")
    else:
        message = f"syntax error in {what}"
    return KrlSyntaxError(message, path=source, line=line, column=column,
                          context=caret_context(text, line, column))
