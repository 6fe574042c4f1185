"""Edits as data, applied to a file's original bytes (never re-print the file).

An edit is an :class:`Insertion` (new text at a character offset of ``SourceFile.text``) or a
byte-level :class:`Patch` (replace ``raw[byte_start:byte_end]``). :func:`apply` copies every
byte outside the patches verbatim, so a file differs from its input only where krlopt wrote.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from krlopt.errors import KrlEncodingError, KrlError
from krlopt.krl.model import SourceFile


@dataclass(frozen=True)
class Insertion:
    """Insert ``text`` (already in the file's newline style) before character ``offset_char``."""

    offset_char: int
    text: str


@dataclass(frozen=True)
class Patch:
    """Replace ``raw[byte_start:byte_end]`` with ``new_bytes`` (start == end: an insertion)."""

    byte_start: int
    byte_end: int
    new_bytes: bytes


def to_patch(source: SourceFile, edit: Insertion | Patch) -> Patch:
    """The byte-level patch of ``edit``, encoded the way ``source`` is encoded."""
    if isinstance(edit, Patch):
        return edit
    if not 0 <= edit.offset_char <= len(source.text):
        raise KrlError(f"{source.path}: insertion offset {edit.offset_char} outside the file")
    try:
        data = source.encode(edit.text)
    except UnicodeEncodeError as exc:
        raise KrlEncodingError(f"inserted text cannot be written in {source.encoding}: {exc.reason}",
                               source.path) from exc
    offset = source.byte_offset(edit.offset_char)
    return Patch(offset, offset, data)


def apply(source: SourceFile, edits: Iterable[Insertion | Patch]) -> bytes:
    """``source.raw`` with ``edits`` applied; unpatched slices are copied byte for byte.

    Insertions at the same offset keep their given order. Overlapping replacements are an error.
    """
    patches = sorted((to_patch(source, e) for e in edits), key=lambda p: (p.byte_start, p.byte_end))
    raw = source.raw
    out: list[bytes] = []
    pos = 0
    for p in patches:
        if p.byte_start < pos or p.byte_end < p.byte_start or p.byte_end > len(raw):
            raise KrlError(f"{source.path}: overlapping or invalid edit at byte {p.byte_start}")
        out.append(raw[pos:p.byte_start])
        out.append(p.new_bytes)
        pos = p.byte_end
    out.append(raw[pos:])
    return b"".join(out)
