"""Plan the text krlopt adds for via points and splice it into a program's original bytes.

Where things go (what the teach pendant or a KRL programmer would do):

* ``.src``: the via point's motion directly before the flagged motion's block (its statement line,
  or its whole inline-form fold), at the same indentation. A ``;@krlopt`` flag line directly above
  the motion stays directly above it: the via goes above the flag. Style follows the flagged
  motion: a legacy ``PTP`` inline form gets a ``PTP ... CONT`` inline form (``templates/
  via_ptp_fold.src.j2``), a spline ``SPTP`` one an ``SPTP ... CONT`` form approximated with
  ``C_Spl`` (legacy and spline motions cannot be approximated into each other); a hidden
  ``;FOLD Parameters`` block of the target is copied in form. A hand-written motion gets one
  plain statement ``PTP XViaJustOptUp C_DIS`` (``SPTP ... C_SPL``) and no PDAT_ACT/BAS lines:
  those would change velocity and acceleration of the flagged move after it too; the blending
  distance is then the program's current ``$APO.CDIS``.
* ``.dat``: ``DECL E6AXIS X<via>`` (plus its FDAT and a new ``PPDATn`` for inline forms) before
  the ENDDAT line, after the last declaration, outside any fold (KSS appends new local points at
  the end of the data list, not into the folds holding external or user declarations), indented
  like the last declaration.
* Values: rounded to the controller's 32-bit REAL and written in the shortest digits that read
  back to it (``names.format_real``); those rounded values are what the edit reports. External
  axes E1..E6 are where the original move has them at half time (see :func:`_external_axes`).

Every plan is re-parsed with the project's parser before it is returned (:func:`verify`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from krlopt.errors import KrlDataError, KrlError
from krlopt.krl.model import Motion, Program, SourceFile

from . import names, version
from .render import render
from .splice import Insertion, Patch, apply

Reparse = Callable[[Program, bytes, bytes], Program]
AXES = ("A1", "A2", "A3", "A4", "A5", "A6")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_HEADER = re.compile(r";FOLD[ \t]+(?P<title>.*?)(?P<gap>[ \t]*);%\{(?P<marker>\w+)\}(?P<meta>.*)$",
                     re.IGNORECASE)


class EmitError(KrlDataError):
    """A via point cannot be written safely (no .dat, odd layout, failed re-parse check)."""


@dataclass(frozen=True)
class PlannedVia:
    """One via point as written."""

    name: str  # point name, e.g. "ViaJustOptUp" (data: X<name> E6AXIS, F<name> FDAT)
    pdat_name: str | None  # "PPDAT8"; None for a plain statement
    via_deg: tuple[float, ...]  # A1..A6 [deg] exactly as written (rounded), shape (6,)
    style: str  # "ptp-fold", "sptp-fold" or "plain"
    motion_line: int  # line of the flagged motion in the original .src
    target: str | None = None  # the flagged motion's target, e.g. "XHOME"


@dataclass
class ProgramEdit:
    """New bytes of a program's .src and .dat, and the via points they contain."""

    src_bytes: bytes
    dat_bytes: bytes
    vias: list[PlannedVia]

    @property
    def via_name(self) -> str:
        return self.vias[0].name

    @property
    def pdat_name(self) -> str | None:
        return self.vias[0].pdat_name

    @property
    def via_deg(self) -> tuple[float, ...]:
        return self.vias[0].via_deg

    @property
    def via_names(self) -> list[str]:
        return [v.name for v in self.vias]

    @property
    def via_values(self) -> list[tuple[float, ...]]:
        return [v.via_deg for v in self.vias]


def _where(program: Program, motion: Motion | None = None) -> dict:
    path = program.src.path if program.src is not None else None
    return {"path": path, "line": motion.line if motion else None, "column": motion.statement.column
            if motion else None}


def _line_start(text: str, offset: int) -> int:
    return text.rfind("\n", 0, offset) + 1


def _line_at(text: str, offset: int) -> str:
    start = _line_start(text, offset)
    end = text.find("\n", offset)
    return text[start:len(text) if end < 0 else end].rstrip("\r")


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip(" \t"))]


def _num(text: str) -> str:
    value = float(text)
    return str(int(value)) if value.is_integer() else names.format_real(value)


def _first(pattern: str, text: str, flags=re.IGNORECASE) -> str | None:
    m = re.search(pattern, text, flags)
    return m.group(1) if m else None


def _decl_text(program: Program, name: str | None, scope: str | None = None) -> str:
    """Source text of declaration ``name`` in the .dat or .src ('' when absent)."""
    if not name:
        return ""
    from ..krl.tree import find_point  # local data first, then the tree's global points

    decl = find_point(program, name, scope)
    return decl.text if decl is not None else ""


def round_via(via_deg: Sequence[float]) -> tuple[tuple[float, ...], list[str]]:
    """(values as written, their text) for six axis angles [deg]."""
    arr = np.asarray(via_deg, dtype=float)
    if arr.shape != (6,) or not np.all(np.isfinite(arr)):
        raise KrlError(f"a via point needs six finite axis values, got {list(via_deg)!r}")
    texts = [names.format_real(v) for v in arr]
    return tuple(float(t) for t in texts), texts


def _external_values(program: Program, name: str | None, literal, scope=None) -> list[float | None]:
    """E1..E6 of a point (None where it gives none)."""
    if literal is not None:
        return [literal.number(f"E{i}") for i in range(1, 7)]
    text = _decl_text(program, name, scope)
    found = [_first(rf"\bE{i}\s+({_NUMBER})", text) for i in range(1, 7)]
    return [None if v is None else float(v) for v in found]


def _external_axes(program: Program, motion: Motion) -> list[str]:
    """``E1 ..`` .. ``E6 ..`` of the via point: where the original move has its external axes at
    half time, i.e. the midpoint of start and target where both give a value, else the one
    that does; an external axis that neither gives is left out (it keeps its position)."""
    target = _external_values(program, motion.target, motion.target_literal)
    start = (_external_values(program, motion.start.point, motion.start.literal, motion.start.scope)
             if motion.start.known else [None] * 6)
    out = []
    for i, (s, e) in enumerate(zip(start, target, strict=True), start=1):
        value = (s + e) / 2 if s is not None and e is not None else (e if e is not None else s)
        if value is not None:
            out.append(f"E{i} {names.format_real(value)}")
    return out


def _reference(program: Program, name: str | None, type_name: str) -> str:
    """Text of declaration ``name``, else of the .dat's last ``type_name`` declaration ('' if none)."""
    text = _decl_text(program, name)
    if text or program.dat is None:
        return text
    same = [d for d in program.dat.declarations if d.type_name == type_name and "{" in d.text]
    return same[-1].text if same else ""


def _fields(values: list[tuple[str, str]], reference: str) -> list[str]:
    """``KEY value`` for the keys the file's own declaration of that type has (all without one).

    Older KSS versions lack some fields (``EXAX_IGN``, ``TQ_STATE``); an unknown field would not load.
    """
    def has(key: str) -> bool:
        return re.search(rf"[{{,]\s*{re.escape(key)}\s", reference, re.IGNORECASE) is not None

    keep = [(k, v) for k, v in values if not reference or has(k)]
    return [f"{k} {v}" for k, v in keep]


def _fdat_of(program: Program, motion: Motion, block: str) -> list[str]:
    """The via's FDAT fields: TOOL_NO, BASE_NO, IPO_FRAME of the target's FDAT (defaults 1, 0, #BASE)."""
    name = (motion.fdat or _first(r"FDAT_ACT\s*=\s*(\w+)", block) or _first(r"STOOL2\s*\(\s*(\w+)", block)
            or (f"F{motion.inline_form.point_name}" if motion.inline_form and motion.inline_form.point_name
                else None))
    text = _decl_text(program, name)
    values = [("TOOL_NO", _first(r"TOOL_NO\s+(-?\d+)", text) or "1"),
              ("BASE_NO", _first(r"BASE_NO\s+(-?\d+)", text) or "0"),
              ("IPO_FRAME", _first(r"IPO_FRAME\s+(#\w+)", text) or "#BASE"),
              ("POINT2[]", '" "'), ("TQ_STATE", "FALSE")]
    return _fields(values, _reference(program, name, "FDAT"))


def _pdat_of(program: Program, motion: Motion, block: str, vel: str, acc_override: float | None = None
             ) -> list[str]:
    """The via's PDAT fields: ACC and GEAR_JERK of the target's PDAT (100 when unknown; ACC
    ``acc_override`` when given), CDIS 500 mm."""
    target = (motion.pdat or _first(r"PDAT_ACT\s*=\s*(\w+)", block)
              or _first(r"SACC_JOINT\s*\(\s*(\w+)", block))
    text = _decl_text(program, target)
    acc = _first(rf"\bACC\s+({_NUMBER})", text) or "100"
    if acc_override is not None:
        acc = f"{float(acc_override):.3f}"
    jerk = _first(rf"\bGEAR_JERK\s+({_NUMBER})", text) or "100"
    values = [("VEL", f"{float(vel):.3f}"), ("ACC", f"{float(acc):.3f}"), ("APO_DIST", "500.000"),
              ("APO_MODE", "#CDIS"), ("GEAR_JERK", f"{float(jerk):.3f}"), ("EXAX_IGN", "0")]
    return _fields(values, _reference(program, target, "PDAT"))


def _params_block(block_lines: list[str], name: str, pdat_fold: str, vel: str) -> dict:
    """The target's hidden ``;FOLD Parameters`` block, rewritten for the via point (or empty)."""
    for i, line in enumerate(block_lines[1:-2], start=1):
        header = line.lstrip().upper().startswith(";FOLD PARAMETERS")
        if header and block_lines[i + 1].lstrip().startswith(";Params"):
            end = block_lines[i + 2]
            if not end.lstrip().upper().startswith(";ENDFOLD"):
                break
            params = block_lines[i + 1]
            params = re.sub(r"(Kuka\.PointName=)[^;]*", rf"\g<1>{name}", params)
            params = re.sub(r"(Kuka\.IsGlobalPoint=)\w+", r"\g<1>False", params)
            params = re.sub(r"(Kuka\.BlendingEnabled=)\w+", r"\g<1>True", params)
            params = re.sub(r"(Kuka\.MoveData(?:Ptp)?Name=)[^;]*", rf"\g<1>{pdat_fold}", params)
            params = re.sub(r"(Kuka\.VelocityPtp=)[^;]*", rf"\g<1>{vel}", params)
            return {"params_header": line, "params_line": params, "params_footer": end}
    return {"params_header": "", "params_line": "", "params_footer": ""}


def _first_version(program: Program) -> str | None:
    for m in program.motions:
        if m.inline_form is not None and m.inline_form.version:
            return m.inline_form.version
    return None


def _fold_context(program: Program, motion: Motion, name: str, pdat_fold: str, tool_base: dict,
                  vel_override: float | None = None) -> dict:
    """Template context for an inline form in the style of the flagged motion's fold (with the
    via's own VEL ``vel_override`` [%] when given)."""
    text = program.src.text
    block = text[motion.block.start:motion.block.end]
    lines = [ln.rstrip("\r") for ln in block.split("\n")]
    while lines and not lines[-1].strip():
        lines.pop()
    header = _line_at(text, motion.block.start)
    m = _HEADER.search(header)
    if m is None:
        raise EmitError(f"cannot read the inline form of the flagged {motion.kind}",
                        **_where(program, motion))
    title = m.group("title")
    vel_text = _first(r"Vel\s*=\s*(" + _NUMBER + ")", title)
    vel = _num(vel_text) if vel_text else _num(str(motion.vel_percent or 100))
    if vel_override is not None:
        vel = _num(f"{float(vel_override):.3f}")
    tool = _first(r"(\bTool\[\d+\](?::\S+)?)", title) or f"Tool[{tool_base.get('TOOL_NO', '1')}]"
    base = _first(r"(\bBase\[\d+\](?::\S+)?)", title) or f"Base[{tool_base.get('BASE_NO', '0')}]"
    meta = m.group("meta")
    if motion.kind == "PTP":
        if "%P" in meta:
            meta = meta[: meta.find("%P")]
        elif meta and not meta.endswith(","):
            meta += ","
        version = (motion.inline_form.version if motion.inline_form else None) or _first_version(program)
        if version and "%R" not in meta:
            meta = f"%R {version}," + meta
    statement_line = _line_at(text, motion.statement.start)
    end_line = lines[-1] if lines and lines[-1].lstrip().upper().startswith(";ENDFOLD") else header
    return {
        "indent": _indent(header), "body_indent": _indent(statement_line), "end_indent": _indent(end_line),
        "name": name, "vel": vel, "vel_real": f"{float(vel):.1f}", "pdat_fold": pdat_fold,
        "pdat": "P" + pdat_fold, "tool": tool, "base": base, "title_gap": m.group("gap"), "metadata": meta,
        **_params_block(lines, name, pdat_fold, vel),
    }


def _insert_offset(program: Program, motion: Motion) -> tuple[int, str]:
    """(character offset of the line the via goes before, that line's indentation)."""
    text = program.src.text
    start = motion.block.start
    if motion.flag is not None and motion.flag.span.start < start:
        start = motion.flag.span.start
    line_start = _line_start(text, start)
    prefix = text[line_start:start]
    if prefix.strip():
        raise EmitError(f"the flagged {motion.kind} shares its line with other code",
                        **_where(program, motion))
    return line_start, _indent(_line_at(text, motion.block.start))


def _dat_insertion(dat_source: SourceFile, program: Program, text: str) -> Insertion:
    """Insertion of declaration lines ``text`` before the ENDDAT line."""
    dat = program.dat
    full = dat_source.text
    enddat = dat.enddat.start
    line_start = _line_start(full, enddat)
    if full[line_start:enddat].strip():
        return Insertion(enddat, dat_source.newline + text)
    return Insertion(line_start, text)


def _dat_indent(program: Program) -> str:
    before = [d for d in program.dat.declarations if d.span.start < program.dat.enddat.start]
    if not before:
        return ""
    last = max(before, key=lambda d: d.span.start)
    text = program.dat.source.text
    line_start = _line_start(text, last.span.start)
    prefix = text[line_start:last.span.start]
    return prefix if not prefix.strip() else ""


def is_via(motion: Motion | None) -> bool:
    """Whether ``motion`` is a via point krlopt wrote (its target is XViaJustOptUp...)."""
    return (motion is not None and motion.kind in ("PTP", "SPTP") and motion.target is not None
            and motion.target.upper().startswith("X" + names.VIA_BASE.upper()))


def existing_via(program: Program, motion: Motion) -> Motion | None:
    """The via point krlopt wrote before ``motion`` earlier (the motion just before it whose target
    is ``XViaJustOptUp*``), or None."""
    for routine in program.routines:
        for i, m in enumerate(routine.motions):
            if m is motion or (m.statement == motion.statement and m.kind == motion.kind):
                return routine.motions[i - 1] if i > 0 and is_via(routine.motions[i - 1]) else None
    return None


def via_values(program: Program, via_motion: Motion) -> tuple[float, ...]:
    """A1..A6 [deg] of an existing via point's E6AXIS declaration, shape (6,)."""
    decl = program.dat.find(via_motion.target) if program.dat is not None else None
    if decl is None:
        raise EmitError(f"no declaration of {via_motion.target} in the .dat", **_where(program, via_motion))
    values = []
    for axis in AXES:
        v = _first(rf"\b{axis}\s+({_NUMBER})", decl.text)
        if v is None:
            raise EmitError(f"{via_motion.target} has no {axis}", **_where(program, via_motion))
        values.append(float(v))
    return tuple(values)


def plan_via_points(program: Program, moves: Sequence[tuple[Motion, Sequence[float]]],
                    reparse: Reparse | None = None,
                    updates: Sequence[tuple[Motion, Sequence[float]]] = (),
                    speeds: Sequence[tuple[float | None, float | None]] | None = None) -> ProgramEdit:
    """Insert one via point before each of ``moves`` (motion, A1..A6 [deg]) of one program, and
    give the existing via motions in ``updates`` new values, all in one edit.

    Names are unique across the program (``ViaJustOptUp``, ``ViaJustOptUp2``, ...), PDAT numbers
    increase from the next free one. ``speeds`` (parallel to ``moves``) gives a via its own VEL and
    ACC [%] (None: the flagged motion's), written into its inline form and PDAT; a plain statement
    has no PDAT, so a lower speed there is an error. ``ProgramEdit.vias`` lists the inserted
    points in the order of ``moves``, then the updated ones. The result is re-parsed and checked before it is
    returned; any problem raises :class:`EmitError` and nothing is returned.
    """
    if program.src is None:
        raise EmitError("program has no .src")
    if program.dat is None:
        raise EmitError(f"{program.name}: no .dat, so there is no place for the via point's data",
                        **_where(program, moves[0][0] if moves else None))
    src, dat_source = program.src, program.dat.source
    taken = names.words(src.text, dat_source.text)
    pdat_n = names.next_pdat_number(taken)
    dat_indent = _dat_indent(program)
    src_edits: list[Insertion] = []
    dat_text: list[str] = []
    vias: list[PlannedVia] = []
    seen: set[int] = set()
    speeds = list(speeds) if speeds is not None else [(None, None)] * len(moves)
    for (motion, via_deg), (via_vel, via_acc) in zip(moves, speeds, strict=True):
        if motion.kind not in ("PTP", "SPTP"):
            raise EmitError(f"via points are for PTP/SPTP moves, not {motion.kind}",
                            **_where(program, motion))
        if motion.block.start in seen:
            raise EmitError("the same motion was given twice", **_where(program, motion))
        seen.add(motion.block.start)
        if existing_via(program, motion) is not None:
            raise EmitError("the motion already has a via point (use update)", **_where(program, motion))
        rounded, value_texts = round_via(via_deg)
        name = names.unique_via_name(taken)
        taken |= {name.upper(), "X" + name.upper(), "F" + name.upper()}
        offset, indent = _insert_offset(program, motion)
        block = src.text[motion.block.start:motion.block.end]
        fdat = _fdat_of(program, motion, block)
        pdat = None
        tool_base = dict(f.split(" ", 1) for f in fdat[:2])
        if motion.inline_form is not None:
            pdat_fold = f"PDAT{pdat_n}"
            pdat_n += 1
            taken |= {pdat_fold, "P" + pdat_fold}
            ctx = _fold_context(program, motion, name, pdat_fold, tool_base, via_vel)
            style = "ptp-fold" if motion.kind == "PTP" else "sptp-fold"
            template = "via_ptp_fold.src.j2" if style == "ptp-fold" else "via_sptp_fold.src.j2"
            text = render(template, src.newline, **ctx)
            pdat = {"name": ctx["pdat"], "fields": _pdat_of(program, motion, block, ctx["vel"], via_acc)}
        else:
            if via_vel is not None or via_acc is not None:
                raise EmitError("a via point with its own VEL/ACC needs an inline form (a PDAT); this "
                                "motion is a plain statement", **_where(program, motion))
            style = "plain"
            approx = "C_DIS" if motion.kind == "PTP" else "C_SPL"
            text = render("via_plain.src.j2", src.newline, indent=indent, kind=motion.kind, name=name,
                          approximation=approx)
            fdat = None
        src_edits.append(Insertion(offset, text))
        axes = [f"{a} {t}" for a, t in zip(AXES, value_texts, strict=True)]
        axes += _external_axes(program, motion)
        dat_text.append(render("via_point.dat.j2", dat_source.newline, indent=dat_indent, name=name,
                               axes=axes, fdat=fdat, pdat=pdat, record=version.comment(name)))
        vias.append(PlannedVia(name, pdat["name"] if pdat else None, rounded, style, motion.line,
                               motion.target))
    dat_edits: list[Insertion | Patch] = []
    if moves:
        dat_edits.append(_dat_insertion(dat_source, program, "".join(dat_text)))
    updated = []
    for via_motion, via_deg in updates:
        patches, planned = _value_patches(program, via_motion, via_deg)
        dat_edits += patches
        updated.append(planned)
    edit = ProgramEdit(apply(src, src_edits), apply(dat_source, dat_edits), vias + updated)
    verify(program, edit, reparse)
    return edit


def plan_via_point(program: Program, motion: Motion, via_deg: Sequence[float],
                   reparse: Reparse | None = None) -> ProgramEdit:
    """Insert one via point A1..A6 ``via_deg`` [deg] before ``motion``; see :func:`plan_via_points`."""
    return plan_via_points(program, [(motion, via_deg)], reparse)


def _value_patches(program: Program, via_motion: Motion, via_deg: Sequence[float]
                   ) -> tuple[list[Patch], PlannedVia]:
    """Patches replacing only the A1..A6 numbers of an existing via point's E6AXIS declaration."""
    decl = program.dat.find(via_motion.target or "") if program.dat is not None else None
    if decl is None or decl.type_name != "E6AXIS":
        raise EmitError(f"no E6AXIS declaration of {via_motion.target}", **_where(program, via_motion))
    dat_source = program.dat.source
    body = dat_source.text[decl.span.start:decl.span.end]
    rounded, value_texts = round_via(via_deg)
    patches = []
    for axis, value in zip(AXES, value_texts, strict=True):
        m = re.search(rf"\b{axis}\s+({_NUMBER})", body, re.IGNORECASE)
        if m is None:
            raise EmitError(f"{via_motion.target} has no {axis}", path=dat_source.path, line=decl.span.line)
        start = dat_source.byte_offset(decl.span.start + m.start(1))
        end = dat_source.byte_offset(decl.span.start + m.end(1))
        patches.append(Patch(start, end, dat_source.encode(value)))
    patches += _record_patches(program, via_motion, decl)
    after = next((m for r in program.routines for i, m in enumerate(r.motions)
                  if i > 0 and r.motions[i - 1] is via_motion), None)
    return patches, PlannedVia(via_motion.target[1:], None, rounded, "update", via_motion.line,
                               after.target if after is not None else None)


def _record_patches(program: Program, via_motion: Motion, decl) -> list[Patch]:
    """Bring the via point's version record up to this version: insert the line when it has none
    (written before 0.2.0), replace an older version's number; nothing when it is current."""
    dat_source = program.dat.source
    span = version.record_span(program, via_motion)
    current = version.comment(via_motion.target[1:])
    if span is None:
        text = dat_source.text
        line_start = _line_start(text, decl.span.start)
        indent = text[line_start:decl.span.start]
        indent = indent if not indent.strip() else ""
        at = dat_source.byte_offset(line_start if not text[line_start:decl.span.start].strip()
                                    else decl.span.start)
        return [Patch(at, at, dat_source.encode(indent + current + dat_source.newline))]
    start, end, recorded = span
    if recorded == version.__version__:
        return []
    return [Patch(dat_source.byte_offset(start), dat_source.byte_offset(end),
                  dat_source.encode(version.__version__))]


def update_via_point(program: Program, via_motion: Motion, via_deg: Sequence[float],
                     reparse: Reparse | None = None) -> ProgramEdit:
    """Replace only the A1..A6 values of an existing via point's E6AXIS declaration (``--update``)."""
    return plan_via_points(program, [], reparse, updates=[(via_motion, via_deg)])


def _default_reparse(program: Program, src_bytes: bytes, dat_bytes: bytes) -> Program:
    """Parse edited bytes with the project's parser, under the original paths and encodings."""
    from krlopt.krl.parse import parse_dat, parse_src
    from krlopt.krl.source import decode_source

    new = parse_src(decode_source(src_bytes, program.src.path, program.src.encoding))
    if program.dat is not None:
        source = program.dat.source
        new.dat = parse_dat(decode_source(dat_bytes, source.path, source.encoding))
    return new


def verify(program: Program, edit: ProgramEdit, reparse: Reparse | None = None) -> Program:
    """Re-parse ``edit`` and check it: one motion more per inserted via point, directly before its
    flagged motion, with its planned values (also for updated ones); all other motions unchanged
    (kind, target, flag, order). Returns the re-parsed program; raises :class:`EmitError`."""
    reparse = reparse or _default_reparse
    try:
        new = reparse(program, edit.src_bytes, edit.dat_bytes)
    except KrlError as exc:
        raise EmitError(f"the edited program does not parse: {exc}", **_where(program)) from exc

    def key(m: Motion) -> tuple:
        # a move a [[move]] entry of krlopt.toml selects has no ;@krlopt line the re-parse could see
        return (m.routine.upper(), m.kind, (m.target or "").upper(), m.flag is not None and m.flag.written)

    inserted = [v for v in edit.vias if v.style != "update"]
    names_in = {"X" + v.name.upper() for v in inserted}
    new_motions = new.motions
    if len(new_motions) != len(program.motions) + len(inserted):
        raise EmitError(f"expected {len(program.motions) + len(inserted)} motions after the edit, "
                        f"found {len(new_motions)}", **_where(program))
    kept = [m for m in new_motions if (m.target or "").upper() not in names_in]
    if [key(m) for m in kept] != [key(m) for m in program.motions]:
        raise EmitError("the edit changed motions it should not touch", **_where(program))
    for via in edit.vias:
        target = "X" + via.name.upper()
        hits = [i for i, m in enumerate(new_motions) if (m.target or "").upper() == target]
        if len(hits) != 1:
            raise EmitError(f"via point X{via.name} found {len(hits)} times after the edit",
                            **_where(program))
        i = hits[0]
        after = new_motions[i + 1] if i + 1 < len(new_motions) else None
        if via.style != "update" and (after is None or existing_via(new, after) is not new_motions[i]
                                      or (after.target or "").upper() != (via.target or "").upper()):
            raise EmitError(f"via point X{via.name} is not directly before its motion", **_where(program))
        if via_values(new, new_motions[i]) != via.via_deg:
            raise EmitError(f"X{via.name} does not hold the planned values", **_where(program))
        if via.pdat_name and (new.dat.find(via.pdat_name) is None or new.dat.find("F" + via.name) is None):
            raise EmitError(f"{via.pdat_name}/F{via.name} missing after the edit", **_where(program))
    return new
