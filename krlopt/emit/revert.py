"""Take krlopt's via points out of a program again, giving back the original bytes of the moves.

What optimize inserts (:mod:`krlopt.emit.plan`, ``templates/via_*.j2``), and so what is removed:

* in the ``.src``: the via's motion block directly before the flagged motion (or its flag line):
  a ``;FOLD PTP ViaJustOptUp.. ;%{PE}.. ;ENDFOLD`` / ``;FOLD SPTP ..`` inline form, or one plain
  ``PTP XViaJustOptUp.. C_DIS`` (``SPTP .. C_SPL``) line; whole lines, each with its newline;
* in the ``.dat``: the record line ``;krlopt <version>: via point X<name>`` and, directly after
  it, ``DECL E6AXIS X<name>``, ``DECL FDAT F<name>`` and the ``DECL PDAT PPDATn`` its inline
  form names (the plain form has neither FDAT nor PDAT); whole lines.

A via point krlopt did not write is refused: its name must start with ``XViaJustOptUp``, its
``.src`` text must be the template's shape, and the ``.dat`` must carry krlopt's record line
right above its declaration. Every removal is checked by re-parsing: the program keeps every
other motion, in order, and no name of a removed via is left.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from krlopt.errors import KrlDataError, KrlError
from krlopt.krl.model import Motion, Program

from . import names, version
from .plan import is_via
from .splice import Patch, apply


class RevertError(KrlDataError):
    """A via point cannot be taken out (not krlopt's, or its lines were edited since)."""


@dataclass(frozen=True)
class ViaPoint:
    """One via point krlopt wrote: its motion, the motion it leads into and its data names."""

    name: str  # "ViaJustOptUp2" (the data: X<name>, F<name>)
    motion: Motion
    following: Motion | None  # the flagged motion after it
    pdat: str | None  # "PPDAT8" of an inline form
    version: str  # the krlopt version of the record line

    @property
    def line(self) -> int:
        return self.motion.line

    def to_dict(self) -> dict:
        nxt = self.following
        return {"via_point": "X" + self.name, "line": self.line, "pdat": self.pdat,
                "move_line": None if nxt is None else nxt.line,
                "move_target": None if nxt is None else nxt.target, "version": self.version}


@dataclass
class Reverted:
    """The new bytes of a program's ``.src`` and ``.dat`` and the via points taken out."""

    src_bytes: bytes
    dat_bytes: bytes
    removed: list[ViaPoint]


def _line_bounds(text: str, start: int, end: int) -> tuple[int, int]:
    """From the start of the line holding ``start`` to after the newline of the line holding ``end - 1``."""
    first = text.rfind("\n", 0, start) + 1
    stop = text.find("\n", max(end - 1, start))
    return first, len(text) if stop < 0 else stop + 1


def _where(program: Program, line: int | None) -> dict:
    return {"path": program.src.path if program.src is not None else None, "line": line}


_PLAIN = re.compile(r"^[ \t]*(S?PTP)[ \t]+X(?P<name>\w+)[ \t]+(C_DIS|C_SPL)[ \t]*\r?\n?$", re.IGNORECASE)
_FOLD_HEAD = re.compile(r"^[ \t]*;FOLD[ \t]+S?PTP[ \t]+(?P<name>\w+)[ \t]+CONT\b", re.IGNORECASE)


def _pdat_of_block(block: str) -> str | None:
    m = re.search(r"PDAT_ACT\s*=\s*(\w+)", block, re.IGNORECASE) or \
        re.search(r"SACC_JOINT\s*\(\s*(\w+)\s*\)", block, re.IGNORECASE)
    return m.group(1) if m else None


def via_points(program: Program, strict: bool = True) -> list[ViaPoint]:
    """Every via point krlopt wrote in ``program`` (checked: see :func:`check_via`), in line order.
    ``strict``: a look-alike (named like one, but not krlopt's) is an error; else it is left out."""
    found = []
    for motion in program.motions:
        if is_via(motion):
            try:
                found.append(check_via(program, motion))
            except RevertError:
                if strict:
                    raise
    return sorted(found, key=lambda v: v.line)


def _following(program: Program, motion: Motion) -> Motion | None:
    for routine in program.routines:
        for i, m in enumerate(routine.motions):
            if m is motion:
                return routine.motions[i + 1] if i + 1 < len(routine.motions) else None
    return None


def check_via(program: Program, motion: Motion) -> ViaPoint:
    """The via point of ``motion`` if krlopt wrote it; else :class:`RevertError` naming file and line."""
    where = _where(program, motion.line)
    following = _following(program, motion)
    if not is_via(motion):
        raise RevertError(f"line {motion.line} is a {motion.kind} to {motion.target or 'a literal'}, not a "
                          f"via point krlopt wrote (those go to X{names.VIA_BASE}...)", **where)
    name = motion.target[1:]
    text = program.src.text
    start, end = _line_bounds(text, motion.block.start, motion.block.end)
    block = text[start:end]
    if motion.inline_form is None:
        m = _PLAIN.match(block)
        if m is None or m.group("name").upper() != name.upper():
            raise RevertError(f"the line of {motion.target} is not the plain via statement krlopt writes "
                              f"('{motion.kind} {motion.target} C_DIS' alone on its line)", **where)
        pdat = None
    else:
        m = _FOLD_HEAD.match(block)
        if m is None or m.group("name").upper() != name.upper() or \
                not re.search(r";ENDFOLD[ \t]*\r?\n?$", block, re.IGNORECASE):
            raise RevertError(f"the inline form of {motion.target} is not the one krlopt writes", **where)
        pdat = _pdat_of_block(block)
    if following is None:
        raise RevertError(f"{motion.target} is not followed by a motion in its routine", **where)
    if program.dat is None:
        raise RevertError(f"{motion.target}: the program has no .dat", **where)
    span = version.record_span(program, motion)
    if span is None:
        raise RevertError(f"{motion.target}: the .dat has no ';krlopt <version>: via point {motion.target}' "
                          "record above its declaration, so krlopt did not write it (or a version before "
                          "0.2.0 did): take it out by hand", **where)
    return ViaPoint(name, motion, following, pdat, span[2])


def _dat_lines(program: Program, via: ViaPoint) -> tuple[int, int]:
    """Character range of the via's record and declaration lines in the .dat (contiguous)."""
    dat = program.dat
    text = dat.source.text
    record_start = version.record_span(program, via.motion)[0]
    first, pos = _line_bounds(text, record_start, record_start + 1)
    wanted = ["X" + via.name, "F" + via.name] + ([via.pdat] if via.pdat else [])
    decls = {d.name.upper(): d for d in dat.declarations}
    for name in wanted:
        decl = decls.get(name.upper())
        if decl is None:
            if name == "X" + via.name:
                raise RevertError(f"no declaration of {name} in the .dat", path=dat.source.path)
            continue
        d_first, d_end = _line_bounds(text, decl.span.start, decl.span.end)
        if d_first != pos:
            raise RevertError(f"{name} is not declared directly below the record of X{via.name} (the .dat "
                              "was edited since krlopt wrote it): take it out by hand",
                              path=dat.source.path, line=decl.span.line)
        pos = d_end
    return first, pos


def _uses(text: str, name: str) -> bool:
    return re.search(rf"(?<![\w$]){re.escape(name)}(?![\w$])", text, re.IGNORECASE) is not None


def revert(program: Program, vias: list[ViaPoint]) -> Reverted:
    """The program with ``vias`` (from :func:`via_points`) taken out, re-parsed and checked."""
    src, dat = program.src, program.dat.source
    src_patches, dat_patches = [], []
    for via in vias:
        start, end = _line_bounds(src.text, via.motion.block.start, via.motion.block.end)
        src_patches.append(Patch(src.byte_offset(start), src.byte_offset(end), b""))
        d_start, d_end = _dat_lines(program, via)
        dat_patches.append(Patch(dat.byte_offset(d_start), dat.byte_offset(d_end), b""))
    result = Reverted(apply(src, src_patches), apply(dat, dat_patches), list(vias))
    _verify(program, result)
    return result


def _verify(program: Program, result: Reverted) -> None:
    from krlopt.krl.parse import parse_dat, parse_src
    from krlopt.krl.source import decode_source

    try:
        new = parse_src(decode_source(result.src_bytes, program.src.path, program.src.encoding))
        dat_source = program.dat.source
        new_dat = parse_dat(decode_source(result.dat_bytes, dat_source.path, dat_source.encoding))
    except KrlError as exc:
        raise RevertError(f"the program does not parse after taking the via points out: {exc}",
                          **_where(program, None)) from exc
    removed = {id(v.motion) for v in result.removed}

    def key(m: Motion) -> tuple:
        return (m.routine.upper(), m.kind, (m.target or "").upper(), m.flag is not None)

    kept = [key(m) for m in program.motions if id(m) not in removed]
    if [key(m) for m in new.motions] != kept:
        raise RevertError("taking the via points out would change other motions", **_where(program, None))
    for via in result.removed:
        for name in ("X" + via.name, "F" + via.name, *([via.pdat] if via.pdat else [])):
            if new_dat.find(name) is not None:
                raise RevertError(f"{name} is still declared after the revert", path=program.dat.source.path)
        if _uses(new.src.text, "X" + via.name):
            raise RevertError(f"X{via.name} is still used in the program after the revert",
                              **_where(program, via.line))
