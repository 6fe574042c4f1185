"""Put a move into joint space: the axis values of its start and end points.

Axis points (E6AXIS, AXIS, literal ``{A1 ..}``) are taken as they are; Cartesian points
(E6POS, POS, FRAME) go through inverse kinematics with the point's Status/Turn and the tool
and base of the motion (FDAT ``TOOL_NO``/``BASE_NO`` looked up in ``$config.dat``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .errors import KrlDataError, KrlError
from .krl.flow import Pos, frames_in_force, module_id
from .krl.flow import code_before as _code_before
from .krl.model import Aggregate, ControllerConfig, Declaration, Frame, Load, Motion, Program
from .krl.tree import find_point, with_edits
from .motion.base import VIA_APPROX, Approximation, NextMotion
from .robot.description import RobotDescription

AXIS_TYPES = {"E6AXIS", "AXIS"}
CARTESIAN_TYPES = {"E6POS", "POS", "FRAME"}
AXIS_KEYS = tuple(f"A{i}" for i in range(1, 7))
# two IK solutions of a Cartesian relative move this close (norm over the axes, deg) to the axes
# before it: which one the controller takes is not known
AMBIGUOUS_DEG = 1.0


@dataclass
class PointContext:
    """What it takes to resolve a Cartesian point: tool, base (None: flange, robot base)."""

    tool_no: int | None = None
    base_no: int | None = None
    tool: Frame | None = None
    base: Frame | None = None
    load: Load | None = None
    problem: str | None = None  # why the tool or base in force is not known (a computed $TOOL = ...)


@dataclass
class JointPoint:
    """A point's axis values [deg] and where they came from."""

    axes: np.ndarray  # (6,)
    name: str | None
    source: str  # "axis" or "ik"


def _where(program: Program, decl: Declaration | None, motion: Motion | None):
    own = (program.dat.declarations if program.dat is not None else []) + program.src_declarations
    if decl is not None and not any(d is decl for d in own):
        decl = None  # a point of another file of the tree ($config.dat, a GLOBAL one): name the motion
    if decl is not None:
        path = program.dat.source.path if program.dat and decl in program.dat.declarations else (
            program.src.path if program.src else None)
        return path, decl.span.line, decl.span.column
    if motion is not None and program.src is not None:
        return program.src.path, motion.statement.line, motion.statement.column
    return None, None, None


def _dat_hint(program: Program, name: str) -> str:
    """What to do about an undeclared point: which file should declare it."""
    if program.dat is None:
        src = program.src.path.name if program.src is not None else program.name
        return (f"{src} has no .dat beside it: put {program.name}.dat next to it "
                f"or declare {name} in the .src")
    return f"declare {name} in {program.dat.source.path.name}"


def _duplicates(program: Program, name: str) -> list[Declaration]:
    """Every real declaration (not an assignment) of ``name`` in the .dat and the .src."""
    decls = (program.dat.declarations if program.dat is not None else []) + program.src_declarations
    key = name.upper()
    return [d for d in decls if d.name.upper() == key and d.index is None
            and not d.text.lstrip().upper().startswith(key)]


def _finite(value, what: str, where) -> float:
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        raise KrlDataError(f"{what} is missing or not a number", *where)
    value = float(value)
    if not math.isfinite(value) or abs(value) > 1e6:
        raise KrlDataError(f"{what} = {value!r} is not a usable number", *where)
    return value


def axes_of(agg: Aggregate, name: str, where) -> np.ndarray:
    """Six axis values from an axis aggregate; a missing or absurd axis is an error."""
    return np.array([_finite(agg.get(k), f"{name}: axis {k}", where) for k in AXIS_KEYS])


_VEL_AXIS = re.compile(r"^\s*\$VEL_AXIS\s*\[\s*([1-6])\s*\]\s*=\s*([-+]?\d+(?:\.\d*)?)\s*$",
                       re.IGNORECASE | re.MULTILINE)


def assigned_vel_percent(program: Program, motion: Motion) -> float | None:
    """VEL [%] that ``$VEL_AXIS[i] = v`` assignments before the motion leave in force: the
    smallest over the axes (axes not assigned count 100 %), so the speed limits krlopt keeps
    are never above the controller's; None when the routine assigns none."""
    last: dict[str, float] = {}
    for match in _VEL_AXIS.finditer(_code_before(program, motion)):
        last[match.group(1)] = float(match.group(2))
    values = [v for v in last.values() if v > 0]
    return min([100.0, *values]) if values else None


def vel_percent(program: Program, motion: Motion) -> float:
    """The move's VEL [%]: its inline form / BAS value, else the speed the flow analysis follows
    to it (set in the routine, in a routine called before it or in its callers), else
    ``$VEL_AXIS`` assignments before it in its routine, else 100. Where the flow cannot tell
    (:func:`speed_unknown`) the move is not optimised; this then gives the written default."""
    if motion.vel_percent:
        return motion.vel_percent
    if motion.speed is not None and motion.speed.known and motion.speed.vel_percent is not None:
        return motion.speed.vel_percent
    return assigned_vel_percent(program, motion) or 100.0


def speed_source(program: Program, motion: Motion) -> str:
    """Where the VEL :func:`vel_percent` gives comes from, for a move's note."""
    vel = vel_percent(program, motion)
    if motion.vel_percent:
        return f"VEL {vel:g} % of its inline form"
    if motion.speed is not None and motion.speed.known and motion.speed.vel_percent is not None:
        return motion.speed.reason
    if assigned_vel_percent(program, motion) is not None:
        return f"VEL {vel:g} % from $VEL_AXIS before it"
    return "VEL 100 %: nothing in the program sets it"


def speed_unknown(motion: Motion) -> str | None:
    """Why the PTP speed in force at ``motion`` is not known (None: it is, or the move's own
    inline form sets it)."""
    if motion.vel_percent or motion.speed is None or motion.speed.known:
        return None
    return motion.speed.reason


_APO_CDIS = re.compile(r"^\s*\$APO\.CDIS\s*=\s*([-+]?\d+(?:\.\d*)?)\s*$", re.IGNORECASE | re.MULTILINE)
_APO_CPTP = re.compile(r"^\s*\$APO\.CPTP\s*=\s*([-+]?\d+(?:\.\d*)?)\s*$", re.IGNORECASE | re.MULTILINE)
DEFAULT_CDIS_MM = 500.0  # assumed $APO.CDIS when neither a PDAT nor the code before the motion sets it
DEFAULT_CPTP_PERCENT = 50.0  # assumed $APO.CPTP likewise (the controller's own default is not known here)


def _pdat_number(program: Program, motion: Motion, key: str) -> float | None:
    decl = program.find_point(motion.pdat) if motion.pdat else None
    return decl.value.number(key) if decl is not None and hasattr(decl.value, "number") else None


def acc_percent(program: Program, motion: Motion) -> float:
    """ACC [%] of the motion's PDAT (100 when it has none or it holds no usable value)."""
    acc = _pdat_number(program, motion, "ACC")
    return float(acc) if acc is not None and 0 < acc <= 100 else 100.0


def approximation(program: Program, motion: Motion) -> Approximation:
    """How the motion blends into the next one, as the program sets it: C_DIS with its PDAT's
    APO_DIST (else the last ``$APO.CDIS =`` before it, else :data:`DEFAULT_CDIS_MM`), C_PTP
    likewise with ``$APO.CPTP``, C_VEL; no approximation: an exact stop."""
    kind = (motion.approximation or "").upper()
    if kind not in ("C_DIS", "C_PTP", "C_VEL"):
        return Approximation()
    value = _pdat_number(program, motion, "APO_DIST")
    if value is None or not 0 <= value < 1e5:
        pattern = _APO_CPTP if kind == "C_PTP" else _APO_CDIS
        found = pattern.findall(_code_before(program, motion))
        value = float(found[-1]) if found else None
    if value is None:
        value = DEFAULT_CPTP_PERCENT if kind == "C_PTP" else DEFAULT_CDIS_MM if kind == "C_DIS" else 100.0
    return Approximation("c" + kind[2:].lower(), float(value))  # cdis, cptp, cvel


def written_timing(program: Program, motion: Motion | None) -> tuple:
    """(VEL %, ACC %, blend) of ``motion`` as the program sets them; (None, None, None) for no
    motion (a move without krlopt's via point)."""
    if motion is None:
        return None, None, None
    return vel_percent(program, motion), acc_percent(program, motion), approximation(program, motion)


def via_approximation(program: Program, motion: Motion) -> Approximation:
    """How the via point krlopt writes before ``motion`` blends: an inline form's via gets its
    own PDAT with APO_DIST 500; a plain ``PTP XVia C_DIS`` (hand-written code) blends with the
    ``$APO.CDIS`` in force there (the last assignment before it, else :data:`DEFAULT_CDIS_MM`)."""
    if motion.inline_form is not None:
        return VIA_APPROX
    found = _APO_CDIS.findall(_code_before(program, motion))
    return Approximation("cdis", float(found[-1]) if found else DEFAULT_CDIS_MM)


def motion_context(program: Program, motion: Motion, config: ControllerConfig | None) -> PointContext:
    """Tool/base/load numbers of a motion: its FDAT (as the pendant's inline forms set them,
    with the load of the tool's number), else ``$TOOL/$BASE/$LOAD`` assignments before it."""
    ctx = PointContext()
    ctx.tool_no, ctx.base_no, load_no, ctx.problem = frames_in_force(program, motion)
    if config is not None:
        if ctx.tool_no:
            ctx.tool = config.tools.get(ctx.tool_no)
        if load_no:
            ctx.load = config.loads.get(load_no)
        if ctx.base_no:
            ctx.base = config.bases.get(ctx.base_no)
    return ctx


def resolve_point(
    desc: RobotDescription,
    program: Program,
    name: str | None,
    literal: Aggregate | None,
    ctx: PointContext,
    near: np.ndarray | None = None,
    motion: Motion | None = None,
    scope: str | None = None,
    edits: tuple = (),
) -> JointPoint:
    """Axis values of a named or literal point (IK for Cartesian ones); raises KrlError.

    A name is looked up in the module ``scope`` (default: the program's), then in the tree's
    GLOBAL data and ``$config.dat``; ``edits`` are fields assigned onto the point in code.
    """
    from .robot.kinematics import Pose, inverse

    decl = find_point(program, name, scope) if name else None
    if edits and literal is None and decl is not None and isinstance(decl.value, Aggregate):
        literal = with_edits(decl.value, edits, decl.type_name)
    elif edits and literal is not None:
        literal = with_edits(literal, edits, None)
    where = _where(program, decl, motion)
    if literal is not None:
        agg, type_name = literal, (literal.type_name or "").upper()
        if not type_name:
            type_name = "E6AXIS" if agg.get("A1") is not None else "E6POS"
    elif decl is None and name and name.startswith("$"):
        raise KrlDataError(f"point {name} is a system variable: its value is known only on the "
                           "controller (name a taught point instead, or ;@krlopt start=POINT)", *where)
    elif decl is None:
        elsewhere = ", nor GLOBAL in the backup tree or in $config.dat" if program.tree is not None else ""
        raise KrlDataError(f"point {name} is not declared in the .dat or .src{elsewhere} "
                           f"({_dat_hint(program, name)})", *where)
    elif not isinstance(decl.value, Aggregate):
        raise KrlDataError(f"point {name} has no value (declared without an initialiser)", *where)
    else:
        agg, type_name = decl.value, decl.type_name.upper()
        twins = _duplicates(program, name) if decl is program.find_point(name) else []
        if len(twins) > 1:
            lines = ", ".join(str(d.span.line) for d in twins)
            raise KrlDataError(f"point {name} is declared {len(twins)} times (lines {lines}): "
                               "keep one declaration", *_where(program, twins[1], None))
    label = name or "literal target"
    if type_name in AXIS_TYPES:
        axes = axes_of(agg, label, where)
        try:
            desc.check_axes(axes, f"{label}")
        except KrlError as exc:
            raise KrlDataError(f"{exc} (software limits of {desc.name}: correct or re-teach the point)",
                               *where) from None
        return JointPoint(axes, name, "axis")
    if type_name not in CARTESIAN_TYPES:
        raise KrlDataError(f"point {label} is of type {type_name}, not an axis or Cartesian point", *where)
    xyzabc = [_finite(agg.get(k), f"{label}: {k}", where) for k in "XYZABC"]
    s, t = agg.number("S"), agg.number("T")
    if ctx.problem:
        raise KrlDataError(f"{label}: {ctx.problem}", *where)
    if ctx.tool_no and ctx.tool is None:
        raise KrlDataError(f"{label}: TOOL_DATA[{ctx.tool_no}] is not in $config.dat "
                           "(give --config or put $config.dat in the backup tree)", *where)
    if ctx.base_no and ctx.base is None:
        raise KrlDataError(f"{label}: BASE_DATA[{ctx.base_no}] is not in $config.dat "
                           "(give --config or put $config.dat in the backup tree)", *where)
    pose = Pose(*xyzabc, s=None if s is None else int(s), t=None if t is None else int(t))
    try:
        axes = inverse(desc, pose, tool=ctx.tool, base=ctx.base, s=pose.s, t=pose.t, near=near)
    except KrlError as exc:
        raise KrlDataError(f"{label}: {exc}", *where) from None
    return JointPoint(np.asarray(axes, dtype=float), name, "ik")


@dataclass
class JointMove:
    """A move in joint space: start and end axis values and the target's tool/base/load."""

    start: JointPoint
    end: JointPoint
    context: PointContext


def previous_motion(program: Program, motion: Motion) -> Motion | None:
    """The motion before ``motion`` in the same routine (None for the routine's first)."""
    routine = [m for r in program.routines for m in r.motions if m.routine == motion.routine]
    index = next((i for i, m in enumerate(routine) if m is motion), 0)
    return routine[index - 1] if index > 0 else None


def origin_motion(program: Program, motion: Motion) -> Motion | None:
    """The motion the start of ``motion`` comes from (its tool and base put the start point
    into joint space): the one on ``start.line`` in this program, the previous one for a flag."""
    info = motion.start
    if info.from_flag:
        return previous_motion(program, motion)
    if info.line is not None and info.scope in (None, module_id(program)):
        return next((m for m in program.motions if m.line == info.line), None)
    return None


def resolve_start(desc: RobotDescription, program: Program, motion: Motion,
                  config: ControllerConfig | None, _chain: int = 0) -> JointPoint:
    """Where ``motion`` starts (the flow analysis' start point), in joint space; after relative
    moves, the point they start from moved by each of them (:func:`apply_shifts`). A Cartesian
    start without Status and Turn is where the motion it comes from ends, resolved near that
    motion's own start as :func:`resolve_move` resolves its end (up to :data:`MAX_CHAIN` back)."""
    info = motion.start
    if not info.known:
        raise KrlDataError(f"start not known ({info.reason})", *_where(program, None, motion))
    steps = info.relative
    before = origin_motion(program, motion) if not steps else _shift_motion(program, steps[0], motion)
    ctx = motion_context(program, before if before is not None else motion, config)

    def point_near(near):
        if info.composed:
            literal = compose_operands(program, info.composed, _where(program, None, motion))
            return resolve_point(desc, program, None, literal, ctx, near=near, motion=motion)
        return resolve_point(desc, program, info.point, info.literal, ctx, near=near, motion=motion,
                             scope=info.scope, edits=info.edits)

    try:
        point = point_near(None)
    except KrlDataError:
        chained = (not steps and before is not None and before is not motion and _chain < MAX_CHAIN
                   and _ends_at(before, info) and _without_status(program, info))
        if not chained:
            raise
        point = point_near(resolve_start(desc, program, before, config, _chain + 1).axes)
    return apply_shifts(desc, program, point, steps, config, motion) if steps else point


MAX_CHAIN = 16  # motions followed back to put a start without Status and Turn near a known one


def _ends_at(motion: Motion, info) -> bool:
    """Whether ``motion``'s target is the start ``info`` (a StartInfo) names."""
    value = motion.target_value
    if info.composed:
        return isinstance(value, Pos) and value.ops == info.composed
    if info.literal is not None:
        held = value.literal if isinstance(value, Pos) else None
        return info.literal is motion.target_literal or info.literal is held
    names = {(motion.target or "").upper()}
    if isinstance(value, Pos):
        names.add((value.ref or "").upper())
    return bool(info.point) and info.point.upper() in names


def _without_status(program: Program, info) -> bool:
    """Whether the start ``info`` names a Cartesian point that gives no Status or no Turn."""
    if info.composed:
        return True  # composed: with S and T only when an operand gives them; without, a FRAME
    agg = info.literal
    if agg is None and (decl := find_point(program, info.point, info.scope)) is not None:
        agg = decl.value
    return (isinstance(agg, Aggregate) and agg.get("A1") is None
            and (agg.number("S") is None or agg.number("T") is None))


def _operand_value(program: Program, operand, missing: str, where) -> Aggregate:
    """The aggregate an operand (krl.model.Operand or Shift: ``literal``, else the declared
    ``point`` in ``scope``; then its field ``edits``) stands for; ``missing`` is the error when
    the point is not a declared aggregate."""
    agg = operand.literal
    if agg is None:
        decl = find_point(program, operand.point, operand.scope)
        if decl is None or not isinstance(decl.value, Aggregate):
            raise KrlDataError(missing, *where)
        agg = decl.value
    return with_edits(agg, operand.edits, None) if operand.edits else agg


def compose_operands(program: Program, operands, where) -> Aggregate:
    """The pose of a geometric expression ``A : B : ...`` of constants (krl.model.Operand):
    the frames composed left to right (``$NULLFRAME`` is the identity), with the Status and
    Turn of the rightmost operand that gives them (none: a FRAME, whose IK needs a near
    position). Raises KrlDataError for an operand not declared or not a Cartesian frame."""
    from .robot.frames import compose, frame_to_matrix, matrix_to_frame

    matrices, status = [], None
    for op in operands:
        if op.literal is None and op.point is None:  # $NULLFRAME
            continue
        agg = _operand_value(program, op, f"{op.point} in the frame expression is not a declared frame",
                             where)
        if any(agg.get(k) is not None for k in AXIS_KEYS):
            raise KrlDataError(f"{op.text} in the frame expression is an axis point, not a frame", *where)
        values = [_finite(agg.get(k, 0.0), f"{op.text}: {k}", where) for k in "XYZABC"]
        matrices.append(frame_to_matrix(values))
        if agg.number("S") is not None and agg.number("T") is not None:
            status = (int(agg.number("S")), int(agg.number("T")))
    fields = dict(zip("XYZABC", matrix_to_frame(compose(*matrices)), strict=True))
    if status is not None:
        fields.update(S=status[0], T=status[1])
    return Aggregate(fields, "E6POS" if status is not None else "FRAME")


def _shift_motion(program: Program, step, motion: Motion) -> Motion:
    """The relative move of ``step`` (a krl.model.Shift) in ``program``; raises when it is in
    another file (its tool and base are that file's)."""
    if step.module == module_id(program):
        found = next((m for m in program.motions if m.line == step.line), None)
        if found is not None:
            return found
    raise KrlDataError(f"the relative move at line {step.line} of {step.module} is in another program: "
                       "its tool and base are not followed there", *_where(program, None, motion))


def apply_shifts(desc: RobotDescription, program: Program, point: JointPoint, steps,
                 config: ControllerConfig | None, motion: Motion) -> JointPoint:
    """``point`` moved by relative moves (krl.model.Shift ``steps``), each as the controller
    runs it: axis offsets ``{A1 10}`` add in joint space; Cartesian ones ``{X 10, C 5}`` move the
    TCP in the move's BASE (default: the translation added, the rotation about the BASE axes at
    the TCP) or TOOL (#TOOL: the offset frame after the TCP frame), with the move's tool and
    base, and keep the configuration: the IK solution with the same Status nearest the axes
    before. Raises KrlDataError when out of reach, outside the axis ranges, or ambiguous."""
    from .robot.frames import frame_to_matrix
    from .robot.kinematics import forward_matrix, inverse_all, status_turn

    axes = np.asarray(point.axes, dtype=float).copy()
    for step in steps:
        rel = _shift_motion(program, step, motion)
        where = _where(program, None, rel)
        label = f"relative move at line {step.line}"
        delta = _operand_value(program, step, f"{label}: offset {step.point} is not a declared aggregate",
                               where)
        keys = {str(k).upper() for k in delta.fields}
        if any(delta.number(f"E{i}") for i in range(1, 7)):
            raise KrlDataError(f"{label}: its offset moves external axes (not followed)", *where)
        if keys & set(AXIS_KEYS) and keys & set("XYZABC"):
            raise KrlDataError(f"{label}: offset {delta.fields} mixes axis and Cartesian fields", *where)
        if keys & set(AXIS_KEYS):
            for i, key in enumerate(AXIS_KEYS):
                axes[i] += _finite(delta.get(key, 0.0), f"{label}: {key}", where)
            try:
                desc.check_axes(axes, label)
            except KrlError as exc:
                raise KrlDataError(str(exc), *where) from None
            continue
        ctx = motion_context(program, rel, config)
        if ctx.problem:
            raise KrlDataError(f"{label}: {ctx.problem}", *where)
        if ctx.tool_no and ctx.tool is None or ctx.base_no and ctx.base is None:
            raise KrlDataError(f"{label}: TOOL_DATA[{ctx.tool_no}] or BASE_DATA[{ctx.base_no}] is not in "
                               "$config.dat", *where)
        offset = frame_to_matrix([_finite(delta.get(k, 0.0), f"{label}: {k}", where) for k in "XYZABC"])
        now = forward_matrix(desc, axes, tool=ctx.tool, base=ctx.base)
        if step.frame == "TOOL":
            target = now @ offset
        else:
            target = now.copy()
            target[:3, 3] += offset[:3, 3]
            target[:3, :3] = offset[:3, :3] @ now[:3, :3]
        try:
            found = inverse_all(desc, target, tool=ctx.tool, base=ctx.base, near=axes)
        except KrlError as exc:
            raise KrlDataError(f"{label}: {exc}", *where) from None
        status = status_turn(desc, axes)[0]
        same = found[status_turn(desc, found)[0] == status] if len(found) else found
        if len(same) == 0:
            raise KrlDataError(f"{label}: no solution keeps the configuration (Status {status}) of the "
                               "position before it", *where)
        dist = np.linalg.norm(same - axes, axis=1)
        order = np.argsort(dist, kind="stable")
        if len(order) > 1 and dist[order[1]] - dist[order[0]] < AMBIGUOUS_DEG:
            raise KrlDataError(f"{label}: two axis solutions are about as near the position before it "
                               f"({dist[order[0]]:.1f} and {dist[order[1]]:.1f} deg): the controller's "
                               "choice is not known", *where)
        axes = np.asarray(same[order[0]], dtype=float)
    return JointPoint(axes, point.name, "relative")


def resolve_end(desc: RobotDescription, program: Program, motion: Motion,
                config: ControllerConfig | None, near=None) -> tuple[JointPoint, PointContext]:
    """Where ``motion`` ends in joint space, with the tool/base/load it moves with; a target
    variable assigned in code before the move (``xP = XST2``) ends where that value is."""
    ctx = motion_context(program, motion, config)
    value = motion.target_value
    if isinstance(value, Pos):
        if value.kind == "composed":
            literal = compose_operands(program, value.ops, _where(program, None, motion))
            return resolve_point(desc, program, None, literal, ctx, near=near, motion=motion), ctx
        if value.kind not in ("point", "literal"):
            raise KrlDataError(f"target {motion.target}: {value.text()}", *_where(program, None, motion))
        if value.rel:  # a relative move: where the robot was, moved by it (and those before)
            base = _shift_motion(program, value.rel[0], motion)
            point = resolve_point(desc, program, value.ref or None, value.literal,
                                  motion_context(program, base, config), motion=motion,
                                  scope=value.scope, edits=value.edits)
            return apply_shifts(desc, program, point, value.rel, config, motion), ctx
        return resolve_point(desc, program, value.ref or None, value.literal, ctx, near=near, motion=motion,
                             scope=value.scope, edits=value.edits), ctx
    return resolve_point(desc, program, motion.target, motion.target_literal, ctx, near=near,
                         motion=motion), ctx


def resolve_move(desc: RobotDescription, program: Program, motion: Motion,
                 config: ControllerConfig | None, first: Motion | None = None) -> JointMove:
    """Start and end of ``motion`` in joint space; raises :class:`KrlDataError` saying why not.

    When krlopt already put its via point before the motion, give that via motion as
    ``first``: the original move starts where the motion before the via point ends.
    """
    # a ;@krlopt start= flag names the move's start, also once krlopt's via point stands before it
    start = resolve_start(desc, program, motion if motion.start.from_flag else (first or motion), config)
    end, ctx = resolve_end(desc, program, motion, config, near=start.axes)
    return JointMove(start, end, ctx)


@dataclass
class WrittenMove:
    """A PTP move as a program has it: joint-space start/end, krlopt's via point if it wrote
    one, the flag's duration (None when the program gives none) and the tool/base/load."""

    start: np.ndarray
    end: np.ndarray
    via: np.ndarray | None
    duration_s: float | None
    vel_percent: float
    context: PointContext
    acc_percent: float = 100.0
    approx: Approximation = field(default_factory=Approximation)  # the move's own blend into the next
    via_approx: Approximation | None = None  # how the via blends, as written (None: no via)
    via_vel_percent: float | None = None  # the via's own VEL/ACC [%], as written
    via_acc_percent: float | None = None


def move_at_line(desc: RobotDescription, program: Program, line: int,
                 config: ControllerConfig | None) -> WrittenMove:
    """The move of the motion statement on ``line`` of the program's .src; raises KrlDataError."""
    from .emit import existing_via, via_values

    motion = next((m for m in program.motions if m.line == line), None)
    if motion is None:
        path = program.src.path if program.src is not None else None
        lines = ", ".join(str(m.line) for m in program.motions[:12])
        raise KrlDataError(f"no motion statement on line {line} (motions on lines {lines}, ...)", path, line)
    via_motion = existing_via(program, motion)
    move = resolve_move(desc, program, motion, config, first=via_motion)
    options = motion.flag.options if motion.flag is not None else {}
    vel, acc, approx = written_timing(program, motion)
    via_vel, via_acc, via_approx = written_timing(program, via_motion)
    return WrittenMove(
        start=move.start.axes, end=move.end.axes,
        via=None if via_motion is None else np.asarray(via_values(program, via_motion), dtype=float),
        duration_s=float(options["duration"]) if "duration" in options else None,
        vel_percent=vel, context=move.context, acc_percent=acc, approx=approx,
        via_approx=via_approx, via_vel_percent=via_vel, via_acc_percent=via_acc)


def blend_target(desc: RobotDescription, program: Program, motion: Motion, config: ControllerConfig | None,
                 near=None) -> tuple[NextMotion | None, str]:
    """(the motion ``motion``'s end blends into, or None; why not known) when its end is
    approximated (:func:`approximation`); (None, "") for an exact stop. A following PTP whose
    target krlopt puts into joint space carries its segment (target, VEL, ACC), with which a
    speed-limited blend is timed (krlopt.motion.timing)."""
    from .krl.next_motion import following_motion
    from .motion.base import PtpSegment

    if not approximation(program, motion).blends:
        return None, ""
    found = following_motion(program, motion)
    if found.motion is None:
        return None, found.reason
    nxt, segment = found.motion, None
    if nxt.kind in ("PTP", "SPTP"):
        try:
            point, _ = resolve_end(desc, program, nxt, config, near=near)
        except KrlError:
            point = None  # timed without the next PTP's own plan
        if point is not None:
            segment = PtpSegment(np.asarray(point.axes, float), vel_percent(program, nxt),
                                 acc_percent(program, nxt))
    return NextMotion(found.label, segment), ""
