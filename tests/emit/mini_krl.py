"""A tiny, independent regex reader of simple KRL programs, for the emit tests.

Enough for hand-written test programs (DEF/END, inline-form folds, plain motions, one DECL per line,
ENDDAT); it is a second implementation to check the emit stage against, not the project's parser.
"""

from __future__ import annotations

import re
from pathlib import Path

from krlopt.krl.model import (
    DatFile,
    Declaration,
    Flag,
    InlineForm,
    Motion,
    Program,
    Routine,
    Span,
    StartInfo,
)
from krlopt.krl.source import decode_source

_MOTION = re.compile(r"^[ \t]*(PTP|SPTP|LIN|SLIN|CIRC|SCIRC)[ \t]+(\w+|\{[^}]*\})(.*)$", re.IGNORECASE)
_DECL = re.compile(r"^[ \t]*(?:DECL[ \t]+)?(?:GLOBAL[ \t]+)?"
                   r"(E6AXIS|E6POS|AXIS|POS|FDAT|PDAT|LDAT|INT|REAL|BOOL)[ \t]+(\w+)", re.IGNORECASE)
_HEADER = re.compile(r"^[ \t]*;FOLD[ \t]+(.*?)[ \t]*;%\{(\w+)\}(.*)$", re.IGNORECASE)


def _lines(text: str):
    """(start offset, end offset without newline, line number, content) per line."""
    pos, number = 0, 1
    for raw in text.splitlines(keepends=True):
        content = raw.rstrip("\r\n")
        yield pos, pos + len(content), number, content
        pos += len(raw)
        number += 1


def read_dat(raw: bytes, path: str = "t.dat") -> DatFile:
    source = decode_source(raw, Path(path))
    decls, enddat, name = [], None, "T"
    for start, end, number, content in _lines(source.text):
        if m := re.match(r"^\s*DEFDAT\s+(\w+)", content, re.IGNORECASE):
            name = m.group(1)
        elif re.match(r"^\s*ENDDAT", content, re.IGNORECASE):
            col = len(content) - len(content.lstrip())
            enddat = Span(start + col, end, number, number, col + 1)
        elif m := _DECL.match(content):
            col = len(content) - len(content.lstrip())
            decls.append(Declaration(m.group(2), m.group(1).upper(), None, content[col:],
                                     Span(start + col, end, number, number, col + 1)))
    assert enddat is not None, "test .dat without ENDDAT"
    return DatFile(source, name, decls, enddat)


def read_program(src_raw: bytes, dat_raw: bytes | None, path: str = "t.src") -> Program:
    source = decode_source(src_raw, Path(path))
    lines = list(_lines(source.text))
    routines: list[Routine] = []
    fold: tuple | None = None  # (header line index, InlineForm) of the open inline form
    depth = 0
    pending: dict | None = None
    for i, (start, end, number, content) in enumerate(lines):
        stripped = content.strip()
        if m := re.match(r"^\s*(?:GLOBAL\s+)?(DEF|DEFFCT)\s+(?:\w+\s+)?(\w+)\s*\(", content, re.IGNORECASE):
            routines.append(Routine(m.group(2), m.group(1).upper(), Span(start, end, number, number)))
        if fold is None and (h := _HEADER.match(content)):
            title, marker, meta = h.groups()
            version = re.search(r"%R ([\d.]+)", meta)
            point = title.split()[1] if len(title.split()) > 1 else None
            form = InlineForm(title, marker, meta, version.group(1) if version else None, point)
            fold, depth = (i, form), 1
            continue
        if fold is not None:
            if stripped.upper().startswith(";FOLD"):
                depth += 1
            elif stripped.upper().startswith(";ENDFOLD"):
                depth -= 1
                if depth == 0 and pending is not None:
                    hs = lines[fold[0]]
                    pending["block"] = Span(hs[0] + len(hs[3]) - len(hs[3].lstrip()), end, hs[2], number)
                    pending["inline_form"] = fold[1]
                    pending["flag_line"] = fold[0] - 1
                    _finish(routines, lines, pending)
                    pending = None
                if depth == 0:
                    fold = None
                continue
        if (m := _MOTION.match(content)) and routines:
            target = m.group(2) if not m.group(2).startswith("{") else None
            col = m.start(1)
            span = Span(start + col, end, number, number, col + 1)
            approx = re.search(r"\b(C_DIS|C_PTP|C_SPL|C_VEL|C_ORI)\b", m.group(3), re.IGNORECASE)
            pending = {"kind": m.group(1).upper(), "target": target, "statement": span, "block": span,
                       "approx": approx.group(1).upper() if approx else None, "inline_form": None,
                       "flag_line": i - 1, "text": content[col:]}
            if fold is None:
                _finish(routines, lines, pending)
                pending = None
    dat = read_dat(dat_raw, str(Path(path).with_suffix(".dat"))) if dat_raw is not None else None
    return Program(Path(path).stem, source, dat, routines, [], folds_used=any(
        m.inline_form for r in routines for m in r.motions))


def _finish(routines: list[Routine], lines, p: dict) -> None:
    flag = None
    if p["flag_line"] >= 0:
        start, end, number, content = lines[p["flag_line"]]
        if content.strip().lower().startswith(";@krlopt"):
            col = len(content) - len(content.lstrip())
            flag = Flag({}, Span(start + col, end, number, number, col + 1))
    routine = routines[-1]
    # test programs are straight-line code: a move starts where the one before it ends
    previous = routine.motions[-1] if routine.motions else None
    start = (StartInfo(True, previous.target) if previous is not None
             else StartInfo(False, reason="first motion of the routine"))
    routine.motions.append(Motion(p["kind"], p["target"], None, None, p["approx"], None, None, None,
                                  p["inline_form"], p["statement"], p["block"], routine.name, flag,
                                  start=start, text=p["text"]))


def reparse(program: Program, src_bytes: bytes, dat_bytes: bytes) -> Program:
    """The emit stage's ``reparse`` hook, with this reader."""
    return read_program(src_bytes, dat_bytes, str(program.src.path))
