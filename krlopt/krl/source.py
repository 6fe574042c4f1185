"""Bytes -> text with the encoding, newline style and final-newline flag recorded.

The decoded text keeps every newline as it was, so ``SourceFile.encode(text)`` (plus the BOM)
gives back ``raw`` exactly and an edit can be spliced into the original bytes.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import KrlEncodingError
from .model import SourceFile

_BOM = b"\xef\xbb\xbf"
# Non-ASCII characters plausible in KRL comments (German, Spanish, Portuguese, ... / Polish,
# Czech, ...) for each 8-bit reading; the reading with fewer implausible characters wins.
_WESTERN = set("ÄÖÜäöüßàáâãçèéêëìíîïñòóôõùúûýÿÀÁÂÃÇÈÉÊËÌÍÎÏÑÒÓÔÕÙÚÛÝ€°µ§´ºª¿¡«»–—‘’“”•…\xa0")
_CENTRAL = set("ĄąĆćČčĎďĘęĚěĹĺĽľŁłŃńŇňŐőŔŕŘřŚśŠšŤťŢţŰűŮůŹźŻżŽžÄÖÜäöüßáéíóúýÁÉÍÓÚÝôÔ°§´–—‘’“”•…\xa0")


def _implausible(text: str, plausible: set[str]) -> int:
    return sum(1 for ch in text if ord(ch) > 127 and ch not in plausible)


def detect_encoding(raw: bytes) -> tuple[str, bool]:
    """(codec, has_bom) for ``raw``: utf-8-sig, utf-8 (or ascii), cp1250, cp1252 or latin-1."""
    if raw.startswith(_BOM):
        return "utf-8-sig", True
    try:
        raw.decode("ascii")
        return "ascii", False
    except UnicodeDecodeError:
        pass
    try:
        raw.decode("utf-8")
        return "utf-8", False
    except UnicodeDecodeError:
        pass
    try:
        as1252 = raw.decode("cp1252")
    except UnicodeDecodeError:
        as1252 = None
    try:
        as1250 = raw.decode("cp1250")
    except UnicodeDecodeError:
        as1250 = None
    if as1250 is not None and _looks_cp1250(as1250, as1252):
        return "cp1250", False
    if as1252 is not None:
        return "cp1252", False
    return "latin-1", False


def _looks_cp1250(as1250: str, as1252: str | None) -> bool:
    """Heuristic: the cp1250 reading has fewer implausible characters than the cp1252 one."""
    if as1252 is None:
        return True
    return _implausible(as1250, _CENTRAL) < _implausible(as1252, _WESTERN)


def newline_style(text: str) -> tuple[str, bool]:
    """(dominant newline, mixed?) of ``text``; files without newlines count as CRLF-less LF."""
    crlf = text.count("\r\n")
    lf = text.count("\n") - crlf
    if crlf == 0 and lf == 0:
        return "\r\n" if "\r" in text else "\n", False
    return ("\r\n" if crlf >= lf else "\n"), crlf > 0 and lf > 0


def decode_source(raw: bytes, path: Path | str = "<input>", encoding: str | None = None) -> SourceFile:
    """A :class:`SourceFile` for bytes ``raw`` (``encoding`` overrides the detection)."""
    path = Path(path)
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")) or (len(raw) > 3 and raw[1:4:2] == b"\x00\x00"):
        raise KrlEncodingError("UTF-16 encoded file: save it as ANSI (cp1252) or UTF-8, as the "
                               "controller writes KRL files", path=path, line=1)
    if b"\x00" in raw:
        offset = raw.index(b"\x00")
        line = raw.count(b"\n", 0, offset) + 1
        raise KrlEncodingError("binary file (NUL byte), not a KRL text file: is it damaged or not "
                               "a .src/.dat?", path=path, line=line)
    bom = raw.startswith(_BOM)
    if encoding is None:
        encoding, bom = detect_encoding(raw)
    elif bom and encoding.replace("_", "-").lower() in ("utf-8", "utf8"):
        encoding = "utf-8-sig"
    try:
        text = raw.decode(encoding)
    except (UnicodeDecodeError, LookupError) as exc:
        pos = getattr(exc, "start", 0)
        line = raw.count(b"\n", 0, pos) + 1
        raise KrlEncodingError(f"cannot decode as {encoding}: {exc}", path=path, line=line) from None
    newline, mixed = newline_style(text)
    final = text.endswith("\n") or text == ""
    return SourceFile(path=path, raw=raw, text=text, encoding=encoding, newline=newline,
                      mixed_newlines=mixed, final_newline=final, bom=bom)


def read_source(path: Path | str, encoding: str | None = None) -> SourceFile:
    """Read ``path`` as a KRL text file; unreadable or binary files raise KrlEncodingError."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise KrlEncodingError(f"cannot read file: {exc.strerror or exc}", path=path) from None
    return decode_source(raw, path, encoding)
