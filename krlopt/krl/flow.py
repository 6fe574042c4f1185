"""Where the robot is: a dataflow analysis of its position over each routine's control flow.

For every motion the analysis computes the set of positions the robot can start from, joined
over all paths of the routine's control-flow graph (:mod:`krlopt.krl.cfg`) with a fixpoint for
loops. A position is a point (a data name, resolved later in the module that declares it, or
globally), a literal aggregate, ``entry`` (wherever the robot was when the routine was
entered) or unknown (with the reason). A Cartesian target is a position of the tool and base
its move runs with (:func:`frame_key`): one point reached under two tools is two positions.
The start is known only when every path agrees.

Calls: each routine gets a summary, the set of positions it ends at (``entry`` in it means a
path that does not move), computed bottom-up on demand; recursion is unknown. Calls to the KUKA
routines of ``grammars/non_moving_calls.toml`` let the position pass. A routine's entry set is
the join of the positions at all its call sites (across the files of a backup tree with a
:class:`~krlopt.krl.tree.TreeIndex`); a routine no call reaches (a program the operator
starts, or a module's main routine analysed without its tree) starts anywhere. Assignments
of points (``xP = XST2``, ``xP.Z = 500``, ``xP = {...}``) are
propagated along the same flow. An interrupt whose handler moves the robot and does not return
to where it was makes the starts after ``INTERRUPT ON`` unknown, also in the routines called
while it is on (an interrupt is valid at its level and below) and, when it is declared
``GLOBAL`` or at the caller's level, after a call that switched it on. A handler that RESUMEs
leaves every routine called from the one that declared the interrupt: after a call during which
it can be on, the robot is where the handler left it.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path

from ..errors import KrlError
from ..resources import grammar_path
from .causes import Armed, Cause, Kind
from .cfg import Cfg, build_cfg, called_in, words
from .hints import apply_move_facts
from .model import Aggregate, Motion, Operand, Program, Routine, Shift, SpeedInfo, StartInfo
from .values import parse_aggregate, split_top

_SIMPLE = re.compile(r"[$A-Za-z_][\w$]*")
_INDEXED = re.compile(r"([$A-Za-z_][\w$]*)\s*\[\s*(\d+(?:\s*,\s*\d+)*)\s*\]")
_ASSIGN = re.compile(r"([A-Za-z_]\w*)\s*(\[[^\]]*\])?\s*(?:\.\s*([A-Za-z_]\w*))?\s*=(?!=)\s*(.+?)\s*$")
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_CALLS_IN = re.compile(r"([$A-Za-z_][\w$]*)[ \t]*\(")
_STRING = re.compile(r'"[^"\n]*"?')
_DEFINES = re.compile(r"^\s*(?:GLOBAL\s+)?DEF(?:FCT\s+\w+)?\s+([$A-Za-z_][\w$]*)\s*\(", re.I | re.M)
_INT_DECL = re.compile(r"(?:GLOBAL\s+)?INTERRUPT\s+DECL\s+(\d+)\s+WHEN\s+.+?\s+DO\s+([$\w]+)\s*\(", re.I)
_INT_SWITCH = re.compile(r"INTERRUPT\s+(ON|OFF)\b(?:\s+(\d+))?", re.I)
_BAS_ARG = re.compile(r"BAS\s*\(\s*#\s*(\w+)", re.I)
_BAS_VALUE = re.compile(r"BAS\s*\(\s*#\s*\w+\s*,\s*(.*?)\s*\)\s*$", re.I)
_VEL_AXIS = re.compile(r"\$VEL_AXIS\s*\[\s*([1-6])\s*\]\s*=\s*(.+?)\s*$", re.I)
# targets that are the robot's current position: the move goes nowhere
CURRENT = {"$AXIS_ACT", "$POS_ACT", "$AXIS_ACT_MES", "$POS_ACT_MES", "$AXIS_ACT_MEAS", "$POS_ACT_MEAS"}
NULLFRAME = "$NULLFRAME"  # the frame {X 0, Y 0, Z 0, A 0, B 0, C 0}: a constant, not the controller's
# in an interrupt handler: where the robot was interrupted (a move there returns)
RETURNING = {"$AXIS_INT", "$POS_INT", "$AXIS_RET", "$POS_RET"}
# bound of every fixpoint (a routine's states, the entries across call sites); the lattices
# are finite, so it is a safety net: what has not settled by then is unknown (Kind.NO_FIXPOINT)
MAX_PASSES = 200  # of one routine's states
MAX_ENTRY_PASSES = 200  # of the entries over all call sites
MAX_SHIFTS = 8  # relative moves followed one after the other from a known position (a loop of them: unknown)
DEAD = ("no path from the start of the routine reaches this motion (dead code after a GOTO, RETURN "
        "or a LOOP without EXIT, or after a call that never returns)")


@cache
def _non_moving() -> dict:
    with open(grammar_path("non_moving_calls.toml"), "rb") as fh:
        return tomllib.load(fh)


@cache
def non_moving_calls() -> tuple[frozenset, frozenset]:
    """(call and function names, BAS actions) that never move the robot, from
    grammars/non_moving_calls.toml."""
    data = _non_moving()
    return (frozenset(k.upper() for k in (*data.get("calls", {}), *data.get("functions", {}))),
            frozenset(a.upper() for a in data.get("bas", {}).get("actions", [])))


@cache
def expression_keywords() -> frozenset:
    """Words followed by "(" in an expression that are keywords or operators, not calls."""
    return frozenset(k.upper() for k in _non_moving().get("expressions", {}).get("keywords", []))


@cache
def non_moving_statements() -> frozenset:
    """Keywords of statements (no call, no assignment) that never move the robot."""
    return frozenset(k.upper() for k in _non_moving().get("statements", {}))


@dataclass(frozen=True)
class Pos:
    """A position the robot can be at; identity is (kind, key, scope, edits, cause, frame)."""

    kind: str  # "point" | "literal" | "composed" | "entry" | "unknown"
    key: str  # upper-case data name ("XP1", "P[3]") or canonical literal text ("" when unknown)
    scope: str | None = None  # module id whose data declares the point; None: global / $config.dat
    edits: tuple = ()  # ((FIELD, value), ...) assigned onto the point before
    ref: str = field(default="", compare=False)  # the data name as written ("xP1")
    label: str = field(default="", compare=False)  # for people: "XP1", "xP (= XST2)", "{A1 0,...}"
    line: int | None = field(default=None, compare=False)  # the motion it comes from
    where: str = field(default="", compare=False)  # "after line 40", "where pick() ends (...)"
    literal: Aggregate | None = field(default=None, compare=False)
    cause: Cause | None = None  # why it is not known (kind "unknown")
    rel: tuple = ()  # model.Shift: relative moves from this point (or the entry) to the position
    ops: tuple = ()  # model.Operand of a "composed" position: the frame expression A : B of constants
    frame: str = ""  # the tool and base a Cartesian target was reached with ("": an axis point)

    def text(self) -> str:
        return self.cause.text() if self.kind == "unknown" else f"{self.label} {self.where}".strip()


ENTRY = Pos("entry", "")
# the speed nothing on the path sets: the written default (BAS(#INITMOV), a program's start)
DEFAULT_SPEED = Pos("literal", "DEFAULT", label="the default speed")


def speed(axes: tuple, line: int, where: str) -> Pos:
    """The PTP speed with ``axes`` ((axis, VEL %), ... all six): its VEL is their smallest."""
    vel = min([100.0, *(v for _, v in axes if v > 0)])
    return Pos("literal", f"VEL {vel:g}", edits=axes, label=f"VEL {vel:g} %", line=line, where=where)


def _axes_of(p: Pos) -> tuple:
    return p.edits if p.key != "DEFAULT" else tuple((i, 100.0) for i in range(1, 7))


PARTIAL = "AXES"  # the key of a speed that sets some axes over the one in force at the entry


def compose_speeds(speeds: frozenset, before: frozenset, callee: str | None = None,
                   line: int | None = None) -> frozenset:
    """``speeds`` (a routine's, with ENTRY and partial ones) over ``before``, the speeds in force
    where it was entered: ENTRY is ``before``, a partial speed sets its axes over each of them."""
    out = []
    for p in speeds:
        if p.kind == "entry":
            out.append(before)
        elif p.kind == "unknown":
            out.append({p if callee is None else unknown(Kind.AFTER_CALL, callee, line, inner=p.cause)})
        else:
            where = p.where if callee is None else f"where {callee}() ends (CALL at line {line})"
            if p.key != PARTIAL:
                out.append({replace(p, where=where)})
                continue
            for q in before:
                if q.kind == "unknown":
                    out.append({q})
                    continue
                axes = dict(_axes_of(q)) if q.kind != "entry" else {}
                axes.update(dict(p.edits))
                axes = tuple(sorted(axes.items()))
                still_partial = q.kind == "entry" or q.key == PARTIAL
                out.append({Pos("literal", PARTIAL, edits=axes, line=p.line, where=where) if still_partial
                            else speed(axes, p.line, where)})
    return union(*out)


def shifted(p: Pos, steps: tuple, where: str | None = None) -> Pos:
    """``p`` moved on by relative moves (model.Shift ``steps``); unknown stays unknown, saying
    after which relative move. ENTRY with steps: the routine's entry moved by them."""
    if not steps:
        return p
    if p.kind == "unknown":  # wrapped once: a loop of relative moves must not nest it further
        if p.cause.kind is Kind.RELATIVE:
            return p
        return unknown(Kind.RELATIVE, line=steps[0].line, detail="from", inner=p.cause)
    if len(p.rel) + len(steps) > MAX_SHIFTS:  # a loop of relative moves: the lattice must stay finite
        return unknown(Kind.RELATIVE, line=steps[-1].line, detail=f"more than {MAX_SHIFTS}")
    moves = ", ".join(step.text() for step in steps)
    label = f"{p.label}, {moves}" if p.rel else f"{p.label} moved by {moves}".strip()
    return replace(p, rel=p.rel + tuple(steps), label=label, line=steps[-1].line,
                   where=where if where is not None else f"after line {steps[-1].line}")


def _entry_shifted(entry: frozenset, p: Pos) -> frozenset:
    """The positions an ENTRY ``p`` stands for (the routine's ``entry``), moved on by its steps."""
    if not p.rel:
        return entry
    return frozenset(shifted(q, p.rel, p.where or None) for q in entry)


def unknown(kind: Kind, subject: str = "", line: int | None = None, **more) -> Pos:
    return Pos("unknown", "", cause=Cause(kind, subject, line, **more))


def unknown_by(cause: Cause) -> Pos:
    return Pos("unknown", "", cause=cause)


def _order(p: Pos):
    if p.kind != "unknown":
        return (p.line or 0, p.where, p.key)
    text = f"?entry:{p.cause.subject}" if p.cause.kind is Kind.ENTRY else p.cause.text()
    return (p.line or 0, p.where, text)


def union(*sets) -> frozenset:
    """Union that keeps, per identity, one deterministic representative (smallest line)."""
    best: dict[Pos, Pos] = {}
    for s in sets:
        for p in s:
            q = best.get(p)
            if q is None or _order(p) < _order(q):
                best[p] = p
    return frozenset(best.values())


@dataclass(frozen=True)
class State:
    positions: frozenset
    env: tuple = ()  # sorted ((NAME, Pos), ...): point variables assigned in the routine
    armed: frozenset = frozenset()  # causes.Armed: the moving interrupts switched on
    speeds: frozenset = frozenset({ENTRY})  # the PTP speeds in force (Pos: ENTRY, VEL v, unknown)


def join(states: list[State]) -> State:
    if len(states) == 1:
        return states[0]
    envs = [dict(s.env) for s in states]
    keys = sorted(set().union(*envs))
    env = []
    for k in keys:
        vals = [e.get(k) for e in envs]
        first = vals[0]
        if all(v == first for v in vals) and first is not None:
            env.append((k, min(vals, key=_order)))
        else:
            env.append((k, unknown(Kind.VAR_DIFFERS, k)))
    return State(union(*(s.positions for s in states)), tuple(env),
                 frozenset().union(*(s.armed for s in states)), union(*(s.speeds for s in states)))


def _base(key: str) -> str:
    """The variable of an env key: "P" of "P[3]" and "P[]", "XP1" of "XP1"."""
    return key.split("[", 1)[0]


def literal_key(agg: Aggregate) -> str:
    return "{" + ",".join(f"{k.upper()} {v}" for k, v in agg.fields.items()) + "}"


def _target_key(text: str) -> str | None:
    """Upper-case key of a simple or constant-indexed data name, else None."""
    if _SIMPLE.fullmatch(text):
        return text.upper()
    m = _INDEXED.fullmatch(text)
    if m:
        inner = re.sub(r"\s+", "", m.group(2))
        return f"{m.group(1).upper()}[{inner}]"
    return None


@dataclass
class Module:
    """One .src file for the analysis."""

    id: str  # resolved path of the .src (or the program name)
    name: str
    routines: list[Routine]
    local_points: frozenset | None = None  # upper names declared in its .dat/.src; None: unknown
    global_points: frozenset = frozenset()  # upper names declared GLOBAL in the tree / $config.dat
    frames: dict = field(default_factory=dict)  # motion line -> frame_key (tool and base in force)


def module_id(program: Program) -> str:
    if program.src is not None and program.src.path is not None:
        return str(Path(program.src.path).resolve())
    return program.name


_FRAME_DATA = re.compile(r"^\s*\$(TOOL|BASE|LOAD)\s*=\s*(TOOL|BASE|LOAD)_DATA\s*\[\s*(\d+)\s*\]\s*$",
                         re.IGNORECASE | re.MULTILINE)
_FRAME_SET = re.compile(r"^[ \t]*\$(TOOL|BASE|LOAD)[ \t]*=(?!=)[ \t]*(.*?)[ \t]*$",
                        re.IGNORECASE | re.MULTILINE)
AXIS_TYPES = frozenset({"E6AXIS", "AXIS"})
_BLOCK_OPEN = re.compile(r"^\s*(IF\b.*\bTHEN\b|SWITCH\b|FOR\b|WHILE\b|LOOP\b|REPEAT\b)", re.IGNORECASE)
_BLOCK_CLOSE = re.compile(r"^\s*(ENDIF|ENDSWITCH|ENDFOR|ENDWHILE|ENDLOOP|UNTIL)\b", re.IGNORECASE)
_BLOCK_ALT = re.compile(r"^\s*(ELSE|CASE|DEFAULT)\b", re.IGNORECASE)


def _routine_begin(program: Program, motion: Motion) -> int:
    """Where the motion's routine begins in the .src text (0 when not found)."""
    routine = next((r for r in program.routines if r.name == motion.routine), None)
    return routine.span.start if routine is not None else 0


def code_before(program: Program, motion: Motion) -> str:
    """The motion's routine up to the motion, comments stripped (hand-written settings in force)."""
    if program.src is None:
        return ""
    lines = program.src.text[_routine_begin(program, motion):motion.block.start].splitlines()
    return "\n".join(line.split(";", 1)[0] for line in lines)


class PathDependent(str):
    """A ``$TOOL``/``$BASE`` whose value in force depends on the path to the motion (the text says
    why): the last assignment before it lies in a branch or loop the motion is not inside."""


def _left_before(text: str, pos: int) -> str | None:
    """How the block holding ``pos`` is left before the end of ``text`` (the motion): "another
    branch" when the motion is in a sibling ELSE/CASE, "a branch" when the block ends first, None
    when the motion is inside the same block (KRL's control statements are one per line)."""
    depth = 0
    for line in text[pos:].splitlines()[1:]:
        if _BLOCK_CLOSE.match(line):
            depth -= 1
            if depth < 0:
                return "a branch or loop that ends before it"
        elif _BLOCK_ALT.match(line) and depth == 0:
            return "another branch than it"
        elif _BLOCK_OPEN.match(line):
            depth += 1
    return None


def assigned_frames(program: Program, motion: Motion) -> dict[str, int | str]:
    """``$TOOL = TOOL_DATA[n]`` (and BASE, LOAD) set earlier in the motion's routine.

    Hand-written code selects tool, base and load by assignment instead of an FDAT; the last
    assignment before the motion is the one in force, unless it lies in a branch or loop the
    motion is not inside: then a tool or base is :class:`PathDependent` (in a sibling branch
    always; after its block ends, when the routine's assignments before the motion differ).
    """
    text = code_before(program, motion)
    found: dict[str, int | str] = {}
    last: dict[str, tuple[int, int]] = {}  # kind -> (position, line) of its last assignment
    seen: dict[str, set] = {}
    for match in _FRAME_SET.finditer(text):
        what, value = match.group(1).upper(), match.group(2).strip()
        plain = _FRAME_DATA.match(match.group(0))
        if plain and plain.group(1).upper() == plain.group(2).upper():
            found[what] = int(plain.group(3))
        elif value.upper() == "$NULLFRAME":  # the flange, the robot's base: no frame
            found[what] = 0
        else:  # $TOOL = TOOL_DATA[1] : xOffset, $BASE = FRAME_LOCAL: known only on the controller
            found[what] = value
        last[what] = (match.start(), text.count("\n", 0, match.start()))
        seen.setdefault(what, set()).add(found[what])
    for what in ("TOOL", "BASE"):
        if what not in last:
            continue
        how = _left_before(text, last[what][0])
        if how is not None and (how.startswith("another") or len(seen[what]) > 1):
            line = program.src.text.count("\n", 0, _routine_begin(program, motion)) + 1 + last[what][1]
            found[what] = PathDependent(f"${what} is set at line {line}, in {how}: which {what.lower()} is "
                                        "in force depends on the path")
    return found


_IPO_MODE_SET = re.compile(r"^[ \t]*\$IPO_MODE[ \t]*=(?!=)[ \t]*(.*?)[ \t]*$", re.IGNORECASE | re.MULTILINE)
_IPO_MODE_WITH = re.compile(r"\$IPO_MODE\s*=\s*#TCP\b", re.IGNORECASE)
EXTERNAL_TCP = "external-TCP mode (the tool is stationary and the base is on the flange)"
_NOT_MODELLED = "which krlopt does not model: a Cartesian point of this move is not put into axes"


def _fdat_of(program: Program, motion: Motion, in_tree: bool = False):
    """The motion's FDAT declaration (FDAT_ACT=..., else F + the X-point's name), or None; with
    ``in_tree``, also a GLOBAL one of the tree or the program's $config.dat (FHOME)."""
    find = program.find_point
    if in_tree and program.tree is not None:
        others = tree_finder(program.tree, program)
        find = lambda name: program.find_point(name) or others(name)  # noqa: E731
    fdat = find(motion.fdat) if motion.fdat else None
    if fdat is None and motion.target and motion.target.upper().startswith("X"):
        fdat = find("F" + motion.target[1:])
    return fdat if fdat is not None and isinstance(fdat.value, Aggregate) else None


def _decl_place(program: Program, decl) -> str:
    dat = program.dat
    path = dat.source.path if dat is not None and any(d is decl for d in dat.declarations) else (
        program.src.path if program.src is not None else None)
    return f"line {decl.span.line}" + (f" of {Path(path).name}" if path is not None else "")


def _src_place(program: Program, text: str, pos: int, first_line: int = 1) -> str:
    """"line N of NAME.src" for position ``pos`` of ``text``, a part of the .src (its lines kept)
    that begins on line ``first_line``."""
    path = program.src.path
    name = Path(path).name if path else program.name
    return f"line {first_line + text.count(chr(10), 0, pos)} of {name}"


def external_tcp(program: Program, motion: Motion) -> str | None:
    """Why the motion may run in external-TCP mode (``$IPO_MODE = #TCP``), naming the file, the
    line and the setting; None when it runs with the base (``#BASE``, the default).

    The mode in force is the FDAT's ``IPO_FRAME`` where the motion has one (its inline form sets
    ``$IPO_MODE`` from it), else ``WITH $IPO_MODE = #TCP`` on the statement, else the last
    ``$IPO_MODE = ...`` before it in its routine, by the conservative rule of
    :func:`assigned_frames` (in a sibling branch, or in a block that ended before it while the
    routine's assignments differ: not known). With none of these, a mode other than ``#BASE``
    set anywhere else in the file may be in force (through a call, or a loop back): not known."""
    fdat = _fdat_of(program, motion, in_tree=True)
    mode = fdat.value.get("IPO_FRAME") if fdat is not None else None
    if isinstance(mode, str) and mode.strip():
        if mode.strip().upper() == "#TCP":
            return (f"{fdat.name} at {_decl_place(program, fdat)} has IPO_FRAME #TCP: {EXTERNAL_TCP}, "
                    f"{_NOT_MODELLED}")
        if motion.inline_form is not None or motion.fdat or "SIPO_MODE" in motion.text.upper():
            return None  # the inline form sets $IPO_MODE from its FDAT; a plain statement does not
    if program.src is None:
        return None
    if _IPO_MODE_WITH.search(motion.text.split(";", 1)[0]):
        where = _src_place(program, "", 0, motion.line)
        return f"WITH $IPO_MODE = #TCP at {where}: {EXTERNAL_TCP}, {_NOT_MODELLED}"
    text = code_before(program, motion)
    sets = list(_IPO_MODE_SET.finditer(text))
    if not sets:
        whole = _uncommented(program.src.text)
        other = next((m for m in _IPO_MODE_SET.finditer(whole) if m.group(1).strip().upper() != "#BASE"),
                     None)
        if other is None:
            return None
        where = _src_place(program, whole, other.start())
        return (f"$IPO_MODE = {other.group(1).strip()} at {where}, and neither "
                "the move's FDAT nor its routine before it sets the mode: the move may run in "
                f"{EXTERNAL_TCP} (through a call or a loop), {_NOT_MODELLED}")
    last = sets[-1]
    first_line = program.src.text.count("\n", 0, _routine_begin(program, motion)) + 1
    value, where = last.group(1).strip(), _src_place(program, text, last.start(), first_line)
    how = _left_before(text, last.start())
    if how is not None and (how.startswith("another") or len({m.group(1).strip().upper() for m in sets}) > 1):
        return (f"$IPO_MODE is set at {where}, in {how}: whether the move runs in {EXTERNAL_TCP} depends on "
                f"the path, {_NOT_MODELLED}")
    if value.upper() == "#BASE":
        return None
    if value.upper() == "#TCP":
        return f"$IPO_MODE = #TCP at {where}: {EXTERNAL_TCP}, {_NOT_MODELLED}"
    return (f"$IPO_MODE = {value} at {where}: a mode computed on the controller, perhaps {EXTERNAL_TCP}, "
            f"{_NOT_MODELLED}")


def _uncommented(text: str) -> str:
    return "\n".join(line.split(";", 1)[0] for line in text.splitlines())


def frames_in_force(program: Program, motion: Motion) -> tuple:
    """(tool, base, load numbers, problem) a motion moves with: its FDAT (as the pendant's inline
    forms set them, with the load of the tool's number), else ``$TOOL/$BASE/$LOAD`` assignments
    before it; a number is None when nothing sets it, ``problem`` says why a frame is not known
    (a computed or path-dependent frame, or external-TCP mode: :func:`external_tcp`)."""
    tcp = external_tcp(program, motion)
    fdat = _fdat_of(program, motion)
    if fdat is not None:
        tool, base = (None if (v := fdat.value.number(k)) is None else int(v) for k in ("TOOL_NO", "BASE_NO"))
        return tool, base, tool, tcp
    assigned = assigned_frames(program, motion)
    computed = [f"${k} = {v}" for k in ("TOOL", "BASE")
                if isinstance(v := assigned.get(k), str) and not isinstance(v, PathDependent)]
    problems = [v for k in ("TOOL", "BASE") if isinstance(v := assigned.get(k), PathDependent)]
    if computed:
        problems.insert(0, f"{' and '.join(computed)} before it: a frame computed on the controller")
    if tcp:
        problems.append(tcp)
    problem = "; ".join(problems) or None
    tool, base = (v if isinstance(v := assigned.get(k), int) else None for k in ("TOOL", "BASE"))
    load = assigned.get("LOAD", tool)
    return tool, base, load if isinstance(load, int) else None, problem


def frame_key(program: Program, motion: Motion, find=None) -> str:
    """What a motion's target is a position of besides its name: the tool and base it moves with
    ("TOOL_DATA[1], BASE_DATA[0]"), "" for an axis target (E6AXIS/AXIS: one position whatever
    the tool). ``find(name)``: the declaration of a point the program does not declare."""
    if motion.target_literal is not None:
        if motion.target_literal.get("A1") is not None:
            return ""
    elif (key := _target_key(motion.target or "")) is not None and not key.startswith("$"):
        name = key.split("[")[0]
        decl = program.find_point(name)
        if decl is None and find is not None:
            decl = find(name)
        if decl is not None and (decl.type_name in AXIS_TYPES
                                 or isinstance(decl.value, Aggregate) and decl.value.get("A1") is not None):
            return ""
    tool, base, _, problem = frames_in_force(program, motion)
    if problem:
        return problem
    return (f"tool {f'TOOL_DATA[{tool}]' if tool else NULLFRAME}, "
            f"base {f'BASE_DATA[{base}]' if base else NULLFRAME}")


def tree_finder(tree, program: Program):
    """``find`` for frame_key: a GLOBAL point of the tree (a krl.tree.TreeIndex) or one of the
    program's $config.dat."""
    def find(name: str):
        hits = tree.global_points.get(name.upper())
        if not hits and (config := tree.config_for(program.src.path if program.src else None)) is not None:
            hits = tree.config_table(config).get(name.upper())
        return hits[-1] if hits else None
    return find


def motion_frames(program: Program, find=None) -> dict[int, str]:
    """frame_key of every motion of ``program`` by line (Module.frames)."""
    return {m.line: frame_key(program, m, find) for m in program.motions}


@dataclass(frozen=True)
class Unparsed:
    """A .src of the tree that does not parse: the names it may call and define, read from its
    text (comments and strings left out), since its statements are not known."""

    file: str
    message: str  # why it does not parse, with the line
    calls: frozenset  # upper-case names followed by "(" (the routines it may call)
    defines: frozenset  # upper-case names of its DEF / DEFFCT

    @classmethod
    def read(cls, path, message: str) -> Unparsed:
        try:
            text = Path(path).read_bytes().decode("latin-1")  # only the ASCII names matter
        except OSError:
            text = ""
        code = "\n".join(_STRING.sub(" ", line).split(";", 1)[0] for line in text.splitlines())
        calls = frozenset(m.group(1).upper() for m in _CALLS_IN.finditer(code))
        defines = frozenset(m.group(1).upper() for m in _DEFINES.finditer(code))
        return cls(str(path), message, calls - defines, defines)


@dataclass
class FlowResults:
    """What the analysis of a whole tree found, by routine id ("<module id>::NAME"): what the
    analysis of one of its programs takes from the others."""

    summaries: dict[str, frozenset] = field(default_factory=dict)  # the positions it ends at
    entries: dict[str, frozenset] = field(default_factory=dict)  # the positions it is entered from
    assigned: dict[str, frozenset] = field(default_factory=dict)  # the names it (or a callee) assigns
    entry_armed: dict[str, frozenset] = field(default_factory=dict)  # Armed interrupts on at its entry
    exit_armed: dict[str, frozenset] = field(default_factory=dict)  # Armed interrupts on when it returns
    resumable: dict[str, frozenset] = field(default_factory=dict)  # (n, handler) that may RESUME in it
    handlers: dict[str, dict[int, str]] = field(default_factory=dict)  # module id -> {n: handler}
    global_handlers: dict[int, tuple] = field(default_factory=dict)  # GLOBAL INTERRUPT n -> (module, handler)
    global_routines: dict[str, str] = field(default_factory=dict)  # NAME -> routine id
    unparsed: tuple = ()  # Unparsed: the files of the tree that do not parse
    speed_summaries: dict[str, frozenset] = field(default_factory=dict)  # the speeds it leaves in force
    speed_entries: dict[str, frozenset] = field(default_factory=dict)  # the speeds in force at its entry
    hints: object = None  # krl.hints.Hints: the project file's facts the analysis used


class Engine:
    """Summaries, entries and starts of the routines of some modules (one file or a tree);
    ``known``: what the analysis of the rest of the tree found."""

    def __init__(self, modules: list[Module], in_tree: bool = False, known: FlowResults | None = None,
                 unparsed: tuple = (), hints=None):
        known = known or FlowResults()
        self.in_tree = in_tree
        self.hints = hints if hints is not None else known.hints  # krl.hints.Hints or None
        self.unparsed: tuple[Unparsed, ...] = tuple(unparsed) or known.unparsed
        self.modules = {m.id: m for m in modules}
        self.routines: dict[str, tuple[Module, Routine]] = {}
        self.local: dict[tuple[str, str], str] = {}
        self.global_routines: dict[str, str] = dict(known.global_routines)
        # module id -> {n: handler} of its INTERRUPT DECLs (a tree's other modules: ``handlers``)
        self.handlers: dict[str, dict[int, str]] = {k: dict(v) for k, v in known.handlers.items()}
        # GLOBAL INTERRUPT DECL n -> (declaring module, handler): it runs in the declaring module
        self.global_handlers: dict[int, tuple[str, str]] = dict(known.global_handlers)
        for mod in modules:
            self.handlers[mod.id] = {}
            for i, r in enumerate(mod.routines):
                rid = f"{mod.id}::{r.name.upper()}"
                self.routines[rid] = (mod, r)
                self.local[(mod.id, r.name.upper())] = rid
                if (i == 0 or r.is_global) and r.name.upper() not in self.global_routines:
                    self.global_routines[r.name.upper()] = rid
        self.known_summaries = dict(known.summaries)
        self.known_speed_summaries = dict(known.speed_summaries)
        self.known_speed_entries = dict(known.speed_entries)
        self.speed_summaries: dict[str, frozenset] = {}
        self.speed_entries: dict[str, frozenset] = {}
        self.known_assigned: dict[str, frozenset] = dict(known.assigned)
        self.assigned_names: dict[str, frozenset] = {}
        self.own_assigned: dict[str, tuple[frozenset, frozenset]] = {}
        self.known_entries = dict(known.entries)
        # moving interrupts on when a routine is entered (from its callers) / when it returns
        self.known_entry_armed: dict[str, frozenset] = dict(known.entry_armed)
        self.known_exit_armed: dict[str, frozenset] = dict(known.exit_armed)
        # (interrupt, handler) that may RESUME while a routine runs, to land after a call above it
        self.known_resumable: dict[str, frozenset] = dict(known.resumable)
        self.resumables: dict[str, frozenset] = {}
        self.declares: dict[str, set[int]] = {}  # routine id -> the interrupts it declares
        self.entry_armed: dict[str, frozenset] = {}
        self.summaries: dict[str, frozenset] = {}
        self.runs: dict[str, tuple[Cfg, list]] = {}
        self.busy: set[str] = set()
        self._calls: dict[tuple, tuple] = {}  # (module, text, line) -> calls_in (the module's facts fixed)
        for mod in modules:
            for r in mod.routines:
                self._collect_handlers(mod, r.body, f"{mod.id}::{r.name.upper()}")

    def _collect_handlers(self, mod: Module, body, rid: str) -> None:
        for s in body:
            if s.kind == "interrupt" and (m := _INT_DECL.search(s.text)):
                self.handlers[mod.id][int(m.group(1))] = m.group(2)
                self.declares.setdefault(rid, set()).add(int(m.group(1)))
                if s.text.lstrip().upper().startswith("GLOBAL"):
                    self.global_handlers.setdefault(int(m.group(1)), (mod.id, m.group(2)))
            for _, _, part in s.parts:
                self._collect_handlers(mod, part, rid)

    @property
    def sources(self) -> str:
        """Where the analysis looks for a routine's source, for reasons."""
        return "the backup tree" if self.in_tree else "this file"

    def results(self) -> FlowResults:
        """Everything the analysis found for these modules (the entries computed now)."""
        for rid in self.routines:
            self.summary(rid)
            self.assigned(rid)
        entries = self.entries()
        return FlowResults(
            summaries=dict(self.summaries), entries=entries, assigned=dict(self.assigned_names),
            entry_armed=dict(self.entry_armed),
            exit_armed={rid: self.exit_armed(rid) for rid in self.routines},
            resumable={rid: self.resumable(rid) for rid in self.routines},
            handlers={k: dict(v) for k, v in self.handlers.items()},
            global_handlers=dict(self.global_handlers), global_routines=dict(self.global_routines),
            unparsed=self.unparsed, speed_summaries=dict(self.speed_summaries),
            speed_entries=dict(self.speed_entries), hints=self.hints)

    # ---- calls --------------------------------------------------------------------------
    def callee(self, mod: Module, name: str, text: str, line: int):
        """("pass", None) | ("rid", routine id) | ("unknown", Cause) for a call."""
        calls, bas = non_moving_calls()
        written = text.split("(")[0].strip()
        if name == "BAS":
            m = _BAS_ARG.match(text)
            if m and m.group(1).upper() in bas:
                return "pass", None
            return "unknown", Cause(Kind.BAS_ACTION, m.group(1) if m else "?", line, mod.id, written)
        if name in calls:
            return "pass", None
        if self.hints and (fact := self.hints.call(name)) is not None:
            return "fact", fact  # the project file says what it does, with its source or without
        rid = self.local.get((mod.id, name)) or self.global_routines.get(name)
        if rid is not None:
            return "rid", rid
        where = self.sources
        failed = [u.file for u in self.unparsed if name in u.defines]
        if failed:
            where += f" ({failed[0]} defines it but does not parse)"
        return "unknown", Cause(Kind.NO_SOURCE, written, line, mod.id, where)

    def calls_in(self, mod: Module, text: str, line: int):
        """(NAME, the text from the name on, how, what) of every call in ``text`` (an
        expression, a statement's called text) as :meth:`callee` sees it; string literals
        are not code."""
        key = (mod.id, text, line)
        if (hit := self._calls.get(key)) is None:  # the same statements are seen on every pass
            code = _STRING.sub(lambda m: " " * len(m.group(0)), text)
            hit = self._calls[key] = tuple(
                (name, code[m.start():], *self.callee(mod, name, code[m.start():], line))
                for m in _CALLS_IN.finditer(code) for name in (m.group(1).upper(),))
        return iter(hit)

    def summary(self, rid: str) -> frozenset:
        """The positions routine ``rid`` ends at (ENTRY: a path that does not move)."""
        if rid in self.summaries:
            return self.summaries[rid]
        if rid not in self.routines:
            return self.known_summaries.get(rid, frozenset({unknown(Kind.NOT_ANALYSED, rid)}))
        if rid in self.busy:
            return frozenset({unknown(Kind.RECURSIVE, self.routines[rid][1].name)})
        cfg, states = self.run(rid)
        out = states[1].positions if states[1] is not None else frozenset()
        self.summaries[rid] = out
        self.speed_summaries[rid] = states[1].speeds if states[1] is not None else frozenset()
        return out

    def speed_summary(self, rid: str) -> frozenset:
        """The PTP speeds routine ``rid`` leaves in force (ENTRY: a path that sets none)."""
        if self.hints and (fact := self.hints.speed(rid.rsplit("::", 1)[-1])) is not None:
            return frozenset({self._fact_speed(fact)})
        if rid not in self.routines:
            return self.known_speed_summaries.get(rid, frozenset({unknown(Kind.NOT_ANALYSED, rid)}))
        if rid in self.busy:
            return frozenset({unknown(Kind.RECURSIVE, self.routines[rid][1].name)})
        self.summary(rid)
        return self.speed_summaries[rid]

    def run(self, rid: str, armed: frozenset = frozenset()):
        """The control-flow graph of ``rid`` and the in-state of each node (entry = ENTRY, with
        the moving interrupts ``armed`` that are on when it is entered)."""
        key = rid if not armed else (rid, armed)
        if key in self.runs:
            return self.runs[key]
        self.busy.add(rid)
        mod, routine = self.routines[rid]
        cfg = build_cfg(routine.name, routine.body, routine.span.line, routine.span.end_line)
        preds = cfg.preds()
        n = len(cfg.nodes)
        ins: list[State | None] = [None] * n
        outs: list[State | None] = [None] * n
        ins[0] = State(frozenset({ENTRY}), armed=armed)
        outs[0] = ins[0]
        for _ in range(MAX_PASSES):
            changed = False
            for node in range(1, n):
                got = [outs[p] for p in preds[node] if outs[p] is not None]
                if not got:
                    continue
                state = join(got)
                if state != ins[node]:
                    ins[node] = state
                    outs[node] = self.transfer(mod, cfg.nodes[node], state, rid)
                    changed = True
            if not changed:
                break
        else:  # a safety net (finite lattice): what did not settle is not known
            why = unknown(Kind.NO_FIXPOINT, f"{routine.name}()", routine.span.line, file=mod.id,
                          detail=str(MAX_PASSES))
            ins = [None if s is None else State(frozenset({why}), speeds=frozenset({why})) for s in ins]
        self.busy.discard(rid)
        self.runs[key] = (cfg, ins)
        return self.runs[key]

    def exit_armed(self, rid: str) -> frozenset:
        """The moving interrupts routine ``rid`` leaves switched on when it returns."""
        if rid not in self.routines:
            return self.known_exit_armed.get(rid, frozenset())
        if rid in self.busy:
            return frozenset()  # recursion: its positions are unknown anyway
        _, states = self.run(rid)
        return states[1].armed if states[1] is not None else frozenset()

    # ---- transfer -----------------------------------------------------------------------
    def point(self, mod: Module, text: str, key: str) -> Pos:
        base = key.split("[")[0]
        scope = mod.id
        if mod.local_points is not None and base not in mod.local_points and base in mod.global_points:
            scope = None
        return Pos("point", key, scope, ref=text, label=text)

    def offset(self, mod: Module, m: Motion, state: State) -> Shift | Pos:
        """The offset of a relative move as a model.Shift, or an unknown Pos saying why not."""
        frame = m.rel_frame or "BASE"
        if m.target_literal is not None:
            return Shift(m.line, mod.id, frame, literal=m.target_literal,
                         literal_key=literal_key(m.target_literal))
        key = _target_key(m.target or "")
        if key is None or key.startswith("$"):
            return unknown(Kind.RELATIVE, m.target or "", m.line, detail="by")
        val = dict(state.env).get(key)
        if val is None and "[" in key:
            val = dict(state.env).get(key.split("[")[0] + "[]")
        if val is not None and val.kind == "literal":
            return Shift(m.line, mod.id, frame, literal=val.literal, literal_key=val.key, edits=val.edits)
        if val is not None and val.kind == "point":
            return Shift(m.line, mod.id, frame, point=val.ref, scope=val.scope, edits=val.edits)
        if val is not None:  # assigned a computed value, or where the robot was
            return unknown(Kind.RELATIVE, m.target, m.line, detail="by", inner=val.cause)
        p = self.point(mod, m.target, key)
        return Shift(m.line, mod.id, frame, point=m.target, scope=p.scope)

    def composition(self, mod: Module, text: str, line: int, env) -> Pos | None:
        """A geometric expression ``A : B : ...`` whose every operand is a constant ($NULLFRAME,
        a literal, a point or a constant-indexed one such as BASE_DATA[1], or a variable
        assigned one): a "composed" position; None when an operand is computed at run time."""
        parts = [p.strip() for p in split_top(text, ":")]
        if not parts or any(not p for p in parts):
            return None
        env = dict(env)
        ops = []
        for part in parts:
            key = _target_key(part)
            if part.startswith("{"):
                try:
                    agg = parse_aggregate(part, "")
                except KrlError:
                    return None
                ops.append(Operand(literal_key(agg), literal=agg))
            elif key == NULLFRAME:
                ops.append(Operand(NULLFRAME))
            elif key is None or key.startswith("$"):
                return None
            elif (val := env.get(key)) is not None:
                if val.kind == "literal":
                    ops.append(Operand(val.key, literal=val.literal, edits=val.edits))
                elif val.kind == "point":
                    ops.append(Operand(val.key, val.ref, val.scope, edits=val.edits))
                else:
                    return None
            else:
                ops.append(Operand(key, part, self.point(mod, part, key).scope))
        label = " : ".join(parts)
        return Pos("composed", ":".join(op.text for op in ops), ops=tuple(ops), label=label)

    def relative(self, mod: Module, m: Motion, state: State) -> frozenset:
        """The positions after a relative move: each position before, moved by its offset."""
        step = self.offset(mod, m, state)
        if isinstance(step, Pos):
            return frozenset({step})
        return frozenset(shifted(p, (step,)) for p in state.positions)

    def target(self, mod: Module, m: Motion, state: State) -> tuple[Pos | None, Pos | None]:
        """(position after the motion or None when it stays, the env value of its target); a
        position it moves to is one of the tool and base it moves with (``Pos.frame``)."""
        pos, value = self._target(mod, m, state)
        if pos is not None and pos.kind in ("point", "literal", "composed") and not m.kind.endswith("_REL"):
            pos = replace(pos, frame=mod.frames.get(m.line, ""))
        return pos, value

    def _target(self, mod: Module, m: Motion, state: State) -> tuple[Pos | None, Pos | None]:
        line = m.line
        if m.kind.endswith("_REL"):
            after = self.relative(mod, m, state)
            if len(after) == 1:
                return next(iter(after)), next(iter(after))
            return unknown(Kind.RELATIVE, line=line, detail="from several"), None
        if m.target_literal is not None:
            key = literal_key(m.target_literal)
            return Pos("literal", key, ref="", label=key, line=line, where=f"after line {line}",
                       literal=m.target_literal), None
        key = _target_key(m.target or "")
        if key is None or key == NULLFRAME:
            composed = self.composition(mod, m.target or "", line, state.env)
            if composed is not None:
                pos = replace(composed, line=line, where=f"after line {line}")
                return pos, pos
            return unknown(Kind.EXPRESSION_TARGET, m.target, line), None
        if key in CURRENT:
            return None, None
        if key in RETURNING:
            return ENTRY, None
        env = dict(state.env)
        val = env.get(key)
        if val is None and "[" in key:
            val = env.get(key.split("[")[0] + "[]")
        if val is not None:
            if val.kind == "unknown":
                return unknown(Kind.TARGET_UNKNOWN, m.target, line, inner=val.cause), val
            label = f"{m.target} (= {val.label})"
            return replace(val, label=label, line=line, where=f"after line {line}"), val
        if key.startswith("$"):
            return unknown(Kind.SYSTEM_TARGET, m.target, line), None
        return replace(self.point(mod, m.target, key), line=line, where=f"after line {line}"), None

    def transfer(self, mod: Module, node, state: State, rid: str) -> State:
        """The state after ``node`` of routine ``rid``."""
        s = node.stmt
        k = node.kind
        if k == "motion":
            pos, _ = self.target(mod, s.motion, state)
            if s.motion.vel_percent and s.motion.kind in ("PTP", "PTP_REL"):  # SPTP ... WITH: this move only
                axes = tuple((i, float(s.motion.vel_percent)) for i in range(1, 7))  # its inline form's BAS
                state = replace(state, speeds=frozenset({speed(axes, s.line, f"set at line {s.line}")}))
            if s.motion.kind.endswith("_REL"):
                return replace(state, positions=self.relative(mod, s.motion, state))
            return state if pos is None else replace(state, positions=frozenset({pos}))
        if k == "call":  # functions in its arguments run first
            state = self._functions(mod, s.text[s.text.find("(") + 1:], s.line, state, rid)
            return self._call(mod, s.name, s.text, s.line, state, rid, args=True)
        if k in ("return", "wait"):  # RETURN f(...), WAIT FOR f(...)
            return self._functions(mod, s.text, s.line, state, rid)
        if k == "assign":
            return self._assign(mod, s.text, s.line, state, rid)
        if k == "brake":
            return replace(state, positions=frozenset({unknown(Kind.BRAKE, line=s.line)}))
        if k == "interrupt":
            return self._interrupt(mod, s.text, s.line, state)
        if k == "resume":  # the program goes on after the call the interrupt stopped, not here
            at = ", ".join("where the interrupt stopped it" if p.kind == "entry" else p.text()
                           for p in sorted(state.positions, key=_order))
            return replace(state, positions=frozenset({unknown(Kind.RESUMES, rid, s.line, detail=at)}))
        if k == "opaque":
            if s.text.split()[0].upper() in non_moving_statements():
                return state
            return replace(state, positions=frozenset({unknown(Kind.UNKNOWN_STATEMENT, s.text.strip(),
                                                               s.line)}))
        if k == "join" and s is not None and s.line == node.line and s.kind != "repeat":
            return self._functions(mod, s.text, s.line, state, rid)  # the head of IF/SWITCH/WHILE/FOR
        return state

    def _call(self, mod, name, text, line, state: State, caller: str, args: bool) -> State:
        how, what = self.callee(mod, name, text, line)
        env = state.env
        if args:  # a variable passed to a routine may come back changed (IN/OUT parameters)
            passed = words(text[text.find("("):])
            env = tuple((k, unknown(Kind.PASSED, k, line, detail=name) if _base(k) in passed else v)
                        for k, v in env)
        if how == "pass":
            return replace(state, env=env, speeds=self._bas_speed(text, line, state.speeds) if name == "BAS"
                           else state.speeds)
        if how == "fact":
            return self._call_fact(mod, what, name, line, state, env)
        if how == "unknown":  # it may move the robot and set the speed
            speeds = frozenset({unknown_by(what)})
            if self.hints and (sp := self.hints.speed(name)) is not None:
                speeds = frozenset({self._fact_speed(sp)})
            return State(frozenset({unknown_by(what)}), env, state.armed, speeds)
        callee = self.routines[what][1].name if what in self.routines else text.split("(")[0].strip()
        changed = self.assigned(what)
        if changed:  # what the callee (or its callees) assigns is not what it was before the call
            table = dict(env)
            for k in changed:
                table[k] = unknown(Kind.ASSIGNED_IN_CALL, k, line, detail=callee)
            for k in table:  # an element the callee assigns may be any element the caller knows
                if k not in changed and _base(k) + "[]" in changed:
                    table[k] = unknown(Kind.ASSIGNED_IN_CALL, f"{_base(k)}[...]", line, detail=callee)
            env = tuple(sorted(table.items()))
        after = self.substitute(self.summary(what), state.positions, callee, line)
        here = self.declares.get(caller, set())
        landing = sorted({(a.number, a.handler) for a in state.armed if a.why.kind is Kind.RESUMES}
                         | self.resumable(what))
        after = union(after, frozenset(unknown(Kind.RESUME_LANDS, h, line, detail=callee, number=n)
                                       for n, h in landing if n in here))
        speeds = compose_speeds(self.speed_summary(what), state.speeds, callee, line)
        return State(after, env, state.armed | self._still_on(mod, what, callee), speeds)

    @staticmethod
    def _fact_speed(fact) -> Pos:
        axes = tuple((i, fact.vel_percent) for i in range(1, 7))
        return speed(axes, fact.cause.line, f"({fact.cause.text()})")

    def _call_fact(self, mod, fact, name: str, line: int, state: State, env) -> State:
        """The state after a call the project file describes."""
        note = fact.cause.text()
        if not fact.moves:
            after = frozenset(p if p.kind != "point" and p.kind != "literal"
                              else replace(p, where=f"{p.where} ({note})".strip()) for p in state.positions)
        elif fact.ends:
            key = _target_key(fact.ends) or fact.ends.upper()
            after = frozenset({replace(self.point(mod, fact.ends, key), line=line, where=f"({note})")})
        else:
            key = literal_key(fact.axes)
            after = frozenset({Pos("literal", key, label=key, line=line, where=f"({note})",
                                   literal=fact.axes)})
        speeds = state.speeds
        if self.hints and (sp := self.hints.speed(name)) is not None:
            speeds = frozenset({self._fact_speed(sp)})
        return State(after, env, state.armed, speeds)

    @staticmethod
    def _bas_speed(text: str, line: int, speeds: frozenset) -> frozenset:
        """The speeds after a BAS call: #PTP_PARAMS sets VEL, #INITMOV the default."""
        action = _BAS_ARG.match(text).group(1).upper()
        if action == "INITMOV":
            return frozenset({replace(DEFAULT_SPEED, line=line, where=f"BAS(#INITMOV) at line {line}")})
        if action != "PTP_PARAMS":
            return speeds
        m = _BAS_VALUE.match(text.strip())
        value = m.group(1) if m else "?"
        if not _NUMBER.fullmatch(value):
            return frozenset({unknown(Kind.SPEED_COMPUTED, f"BAS(#PTP_PARAMS, {value})", line)})
        axes = tuple((i, float(value)) for i in range(1, 7))
        return frozenset({speed(axes, line, f"set at line {line}")})

    def resumable(self, rid: str) -> frozenset:
        """(interrupt, handler) whose handler may RESUME while routine ``rid`` runs (switched on
        in it or in a routine it calls) and that ``rid`` does not declare: the program goes on
        after a call further up, at the routine that declares it."""
        if rid in self.resumables:
            return self.resumables[rid]
        if rid not in self.routines:
            return self.known_resumable.get(rid, frozenset())
        if rid in self.busy:
            return frozenset()  # recursion: the positions after it are unknown anyway
        self.resumables[rid] = frozenset()
        mod, _ = self.routines[rid]
        cfg, ins = self.run(rid)
        out = {(a.number, a.handler) for st in ins if st is not None for a in st.armed
               if a.why.kind is Kind.RESUMES}
        for node in cfg.nodes:
            text = called_in(node.stmt) if node.stmt is not None and node.kind != "motion" else ""
            for _, _, how, callee in self.calls_in(mod, text, node.line):
                if how == "rid" and callee != rid:
                    out |= self.resumable(callee)
        here = self.declares.get(rid, set())
        self.resumables[rid] = frozenset(item for item in out if item[0] not in here)
        return self.resumables[rid]

    def _still_on(self, mod: Module, rid: str, callee: str) -> frozenset:
        """The callee's moving interrupts that stay valid in the caller after it returns: those
        declared GLOBAL or in the caller's module (one declared only down in the callee ends
        with it)."""
        here = self.handlers.get(mod.id, {})
        return frozenset(item.seen_from(callee) for item in self.exit_armed(rid)
                         if item.number in self.global_handlers or item.number in here)

    def assigned(self, rid: str) -> frozenset:
        """Upper-case names routine ``rid`` and the routines it calls (also in conditions,
        arguments, RETURN and WAIT FOR) assign (``NAME[]`` for an array element): after a call
        their values are not the caller's."""
        if rid in self.assigned_names:
            return self.assigned_names[rid]
        if rid not in self.routines:
            return self.known_assigned.get(rid, frozenset())
        out: set[str] = set()
        seen, todo = {rid}, [rid]
        while todo:  # every routine it reaches, each with its own assignments (recursion included)
            here = todo.pop()
            if here not in self.routines:
                out |= self.known_assigned.get(here, frozenset())
                continue
            names, callees = self._own_assigned(here)
            out |= names
            todo += [c for c in callees if c not in seen]
            seen |= callees
        self.assigned_names[rid] = frozenset(out)
        return self.assigned_names[rid]

    def _own_assigned(self, rid: str) -> tuple[frozenset, frozenset]:
        """(names routine ``rid`` assigns itself, the routines of the tree it calls)."""
        if rid in self.own_assigned:
            return self.own_assigned[rid]
        mod, routine = self.routines[rid]
        out: set[str] = set()
        callees: set[str] = set()
        stack = list(routine.body)
        while stack:
            st = stack.pop()
            for _, _, part in st.parts:
                stack.extend(part)
            if st.kind == "assign" and (m := _ASSIGN.fullmatch(st.text.strip())):
                out.add(m.group(1).upper() + ("[]" if m.group(2) else ""))
                if m.group(2):
                    out.add(m.group(1).upper())
            text = f"{called_in(st)} {st.end_text}"
            for _, _, how, callee in self.calls_in(mod, text, st.line):
                if how == "rid":
                    callees.add(callee)
        self.own_assigned[rid] = (frozenset(out), frozenset(callees))
        return self.own_assigned[rid]

    @staticmethod
    def substitute(summary: frozenset, positions: frozenset, callee: str, line: int) -> frozenset:
        """The positions after a call: ENTRY in the callee's summary is where the caller was."""
        out = []
        for p in summary:
            if p.kind == "entry":
                ends = f"where {callee}() ends (CALL at line {line})"
                out.append(_entry_shifted(positions, replace(p, where=ends)))
            elif p.kind == "unknown":
                out.append({unknown(Kind.AFTER_CALL, callee, line, inner=p.cause)})
            else:
                out.append({replace(p, where=f"where {callee}() ends (CALL at line {line})")})
        return union(*out)

    def _functions(self, mod, text, line, state: State, caller: str) -> State:
        """Functions of the tree called in an expression (an assignment, an IF or WHILE
        condition) that move the robot or assign variables act like a call statement."""
        for name, called, how, rid in self.calls_in(mod, text, line):
            if name in expression_keywords():
                continue
            acts = how == "rid" and (self.summary(rid) != frozenset({ENTRY}) or self.assigned(rid))
            if how == "fact" or acts:
                state = self._call(mod, name, called, line, state, caller, args=False)
            elif how == "unknown":  # a function whose source is not in the tree: it may move
                why = unknown(Kind.NO_SOURCE_FUNCTION, called.split("(")[0].strip(), line, file=mod.id,
                              detail=self.sources)
                state = replace(state, positions=frozenset({why}), speeds=frozenset({why}))
        return state

    def _assign(self, mod, text, line, state: State, caller: str) -> State:
        state = self._functions(mod, text, line, state, caller)
        if (v := _VEL_AXIS.fullmatch(text.strip())) is not None:
            return replace(state, speeds=self._axis_speed(int(v.group(1)), v.group(2), line, state.speeds))
        m = _ASSIGN.fullmatch(text.strip())
        if m is None or text.lstrip().startswith("$"):
            return state
        name, index, fld, rhs = m.group(1).upper(), m.group(2), m.group(3), m.group(4)
        env = dict(state.env)
        if index is not None:
            inner = re.sub(r"\s+", "", index[1:-1])
            if not re.fullmatch(r"\d+(,\d+)*", inner):
                why = unknown(Kind.VAR_INDEX, name, line)
                env = {k: (why if _base(k) == name else v) for k, v in env.items()}  # P[1] may be it too
                env[name + "[]"] = why
                return replace(state, env=tuple(sorted(env.items())))
            name = f"{name}[{inner}]"
        if fld is not None:
            base = env.get(name) or self.point(mod, m.group(1), name)
            if base.kind == "unknown":
                return state
            if _NUMBER.fullmatch(rhs) and base.kind in ("point", "literal"):
                edits = tuple(e for e in base.edits if e[0] != fld.upper()) + ((fld.upper(), float(rhs)),)
                env[name] = replace(base, edits=edits, label=f"{base.label} with {fld.upper()} {rhs}")
            else:
                env[name] = unknown(Kind.FIELD_COMPUTED, f"{m.group(1)}.{fld}", line, detail=rhs)
            return replace(state, env=tuple(sorted(env.items())))
        env[name] = self._value(mod, rhs, line, name, dict(state.env), state.positions)
        return replace(state, env=tuple(sorted(env.items())))

    @staticmethod
    def _axis_speed(axis: int, rhs: str, line: int, speeds: frozenset) -> frozenset:
        """The speeds after ``$VEL_AXIS[axis] = rhs``: the other axes keep theirs (100 % where
        nothing on the path set them)."""
        if not _NUMBER.fullmatch(rhs):
            return frozenset({unknown(Kind.SPEED_COMPUTED, f"$VEL_AXIS[{axis}] = {rhs}", line)})
        partial = Pos("literal", PARTIAL, edits=((axis, float(rhs)),), line=line, where=f"set at line {line}")
        return compose_speeds(frozenset({partial}), speeds)

    def _value(self, mod, rhs: str, line: int, name: str, env: dict, positions: frozenset) -> Pos:
        if rhs.startswith("{"):
            try:
                agg = parse_aggregate(rhs, "")
            except KrlError:
                return unknown(Kind.VALUE_UNREADABLE, name, line, detail=rhs)
            key = literal_key(agg)
            return Pos("literal", key, label=key, line=line, where=f"assigned at line {line}", literal=agg)
        key = _target_key(rhs)
        if key is None or key == NULLFRAME:
            if (composed := self.composition(mod, rhs, line, env)) is not None:
                return replace(composed, line=line, where=f"assigned at line {line}")
            return unknown(Kind.COMPUTED, name, line, detail=rhs)
        if key in env:
            return env[key]
        if key in CURRENT:
            return _current(positions, name, rhs, line)
        if key.startswith("$"):
            return unknown(Kind.SYSTEM_VALUE, name, line, detail=rhs)
        return replace(self.point(mod, rhs, key), line=line, where=f"assigned at line {line}")

    def _interrupt(self, mod, text, line, state: State) -> State:
        m = _INT_SWITCH.search(text)
        if m is None:
            return state
        number = int(m.group(2)) if m.group(2) else None
        if m.group(1).upper() == "OFF":
            kept = frozenset(a for a in state.armed if number is not None and a.number != number)
            return replace(state, armed=kept)
        armed = set(state.armed)
        own = {n: (mod.id, h) for n, h in self.handlers.get(mod.id, {}).items()}
        declared = sorted({**self.global_handlers, **own}.items())
        if number is not None and all(n != number for n, _ in declared):
            # switched on here, declared up in a caller's module: any module's declaration of it
            declared = [(number, (mid, table[number])) for mid, table in sorted(self.handlers.items())
                        if number in table]
        if number is not None and not declared:  # declared nowhere the analysis can see
            armed.add(Armed(number, "", line, Cause(Kind.NO_DECL, "", line, mod.id, self.sources, number)))
        for n, (where, handler) in declared:
            if number is not None and n != number:
                continue
            rid = f"{where}::{handler.upper()}"
            if where != mod.id and (rid in self.routines or rid in self.known_summaries):
                how, what = "rid", rid  # a local routine of the module that declared it
            else:
                how, what = self.callee(mod, handler.upper(), handler + "()", line)
            if how == "pass" or (self.hints and self.hints.interrupt(n, handler) is not None):
                continue
            if how == "fact":
                if not what.moves:
                    continue
                ends = f"{what.ends or literal_key(what.axes)} ({what.cause.text()})"
                why = Cause(Kind.HANDLER_MOVES, handler, line, mod.id, ends, n)
            elif how == "rid":
                summ = self.summary(what)
                resumes = sorted((p.cause for p in summ
                                  if p.kind == "unknown" and p.cause.kind is Kind.RESUMES),
                                 key=Cause.text)
                if resumes:  # it does not come back: the program goes on after a call further up
                    armed.add(Armed(n, handler, line, resumes[0]))
                    continue
                if summ == frozenset({ENTRY}):
                    continue  # does not move, or returns to where it was
                ends = ", ".join(p.text() if p.kind != "unknown" else f"a position not known ({p.text()})"
                                 for p in sorted(summ, key=_order) if p.kind != "entry")
                why = (Cause(Kind.HANDLER_MOVES, handler, line, mod.id, ends, n) if ends
                       else Cause(Kind.HANDLER_NEVER_RETURNS, handler, line, mod.id, number=n))
            else:
                why = Cause(Kind.HANDLER_NO_SOURCE, handler, line, mod.id, self.sources, n)
            armed.add(Armed(n, handler, line, why))
        return replace(state, armed=frozenset(armed))

    # ---- entries and starts ---------------------------------------------------------------
    def entries(self) -> dict[str, frozenset]:
        """Where each routine of these modules can be entered: the join over its call sites.
        The join is a fixpoint over the call sites, bounded by MAX_ENTRY_PASSES: should it not settle,
        every routine whose entry still changed is entered from an unknown place (NO_FIXPOINT)."""
        result: dict[str, frozenset] = {}
        fixed: set[str] = set()  # entries the project file names
        for mod in self.modules.values():
            for i, r in enumerate(mod.routines):
                rid = f"{mod.id}::{r.name.upper()}"
                if rid in self.known_entries:
                    result[rid] = self.known_entries[rid]
                elif self.hints and (fact := self.hints.start(r.name, mod.id)) is not None:
                    result[rid] = frozenset({self._start_fact(mod, fact)})
                    fixed.add(rid)
                elif not self.in_tree and (i == 0 or r.is_global):
                    result[rid] = frozenset({unknown(Kind.ENTRY, r.name)})  # one file: callers not known
                else:  # the join over the call sites (in a tree: a program it does not call starts anywhere)
                    result[rid] = frozenset()
        sites = []
        for rid, (mod, _) in self.routines.items():
            cfg, ins = self.run(rid)
            for at, (node, state) in enumerate(zip(cfg.nodes, ins, strict=True)):
                if state is None:
                    continue
                text = called_in(node.stmt) if node.stmt is not None and node.kind != "motion" else ""
                for _, called, how, callee in self.calls_in(mod, text, node.line):
                    if how == "rid" and callee in self.routines and callee not in self.known_entries:
                        written = called.split("(")[0].strip()
                        sites.append((rid, callee, state.positions, written, node.line, at, state.speeds))
        called = {callee for _, callee, *_ in sites}
        for failed in self.unparsed:  # its calls are not known: each routine it names may be called
            for rid, (_, r) in self.routines.items():
                name = r.name.upper()
                if name not in failed.calls or rid in self.known_entries:
                    continue
                if self.global_routines.get(name) == rid:  # what a call from another file finds
                    result[rid] = union(result[rid], {unknown(Kind.PARSE_FAILED, r.name, file=failed.file,
                                                              detail=failed.message)})
                    called.add(rid)
        armed = {rid: self.known_entry_armed.get(rid, frozenset()) for rid in self.routines}
        for rid, (_, r) in self.routines.items():
            if rid not in called and not result[rid]:
                result[rid] = frozenset({unknown(Kind.ENTRY, r.name)})  # no call reaches it
        speeds = {rid: self.known_speed_entries.get(rid) or self._initial_speeds(result[rid], rid in called)
                  for rid in self.routines}
        for _ in range(MAX_ENTRY_PASSES):
            changed = set()
            for caller, callee, positions, name, line, at, speeds_here in sites:
                new = union(speeds[callee], compose_speeds(speeds_here, speeds[caller]))
                if new != speeds[callee]:
                    speeds[callee] = new
                    changed.add(callee)
                here = self.substitute_entry(positions, result.get(caller, frozenset()), name, line)
                new = union(result[callee], here)
                if new != result[callee] and callee not in fixed:
                    result[callee] = new
                    changed.add(callee)
                state = self.run(caller, armed[caller])[1][at]  # with the caller's own inherited ones
                caller_name = self.routines[caller][1].name
                inherited = armed[callee] | frozenset(
                    item.seen_from(caller_name) for item in (state.armed if state is not None else ()))
                if inherited != armed[callee]:
                    armed[callee] = inherited
                    changed.add(callee)
            if not changed:
                break
        else:  # not settled: the entries still changing are not known
            for rid in changed:
                _, r = self.routines[rid]
                result[rid] = frozenset({unknown(Kind.NO_FIXPOINT, f"the entries of {r.name}()", r.span.line,
                                                 file=self.routines[rid][0].id,
                                                 detail=str(MAX_ENTRY_PASSES))})
        self.entry_armed = armed
        self.speed_entries = {rid: value or frozenset({DEFAULT_SPEED}) for rid, value in speeds.items()}
        for mod in self.modules.values():
            for r in mod.routines:
                rid = f"{mod.id}::{r.name.upper()}"
                if not result[rid]:
                    result[rid] = frozenset({unknown(Kind.ENTRY, r.name)})
        return result

    def _start_fact(self, mod: Module, fact) -> Pos:
        where = f"({fact.cause.text()})"
        if fact.axes is not None:
            key = literal_key(fact.axes)
            return Pos("literal", key, label=key, where=where, literal=fact.axes)
        key = _target_key(fact.point) or fact.point.upper()
        return replace(self.point(mod, fact.point, key), where=where)

    @staticmethod
    def _initial_speeds(entry: frozenset, called: bool) -> frozenset:
        """The speeds at a routine's entry before the call sites join in: the default where it
        is entered from where no call is seen (a program's start), a file that does not parse
        may set any speed."""
        start = any(p.kind == "unknown" and p.cause.kind is Kind.ENTRY for p in entry)
        out = {DEFAULT_SPEED} if start or not called else set()
        failed = {p for p in entry if p.kind == "unknown" and p.cause.kind is Kind.PARSE_FAILED}
        return frozenset(out | failed)

    @staticmethod
    def substitute_entry(positions: frozenset, entry: frozenset, name: str, line: int) -> frozenset:
        out = []
        for p in positions:
            if p.kind == "entry":
                out.append(_entry_shifted(entry, p))
            elif p.kind == "unknown":
                out.append({p})
            else:
                out.append({replace(p, where=f"{p.where}, before CALL {name}() at line {line}")})
        return union(*out)

    def analyse(self, entries: dict[str, frozenset]) -> None:
        """Set ``Motion.start`` (and ``target_value``) of every motion of these modules."""
        for rid, (mod, routine) in self.routines.items():
            cfg, ins = self.run(rid, self.entry_armed.get(rid, frozenset()))
            entry = entries.get(rid, frozenset({unknown(Kind.ENTRY, routine.name)}))
            speed_entry = self.speed_entries.get(rid, frozenset({DEFAULT_SPEED}))
            for node, state in zip(cfg.nodes, ins, strict=True):
                if node.kind != "motion":
                    continue
                motion = node.stmt.motion
                if state is None:
                    motion.start = StartInfo(False, reason=DEAD)
                    continue
                _, value = self.target(mod, motion, state)
                motion.target_value = _at_entry(value, entry, routine.name)
                motion.start = decide(motion, state, entry, routine.name, first=motion is routine.motions[0])
                motion.speed = decide_speed(state.speeds, speed_entry)


def _current(positions: frozenset, name: str, rhs: str, line: int) -> Pos:
    """The value of ``name = $AXIS_ACT`` (or $POS_ACT): where the robot is at that line, the one
    position every path leaves it at (ENTRY: where the routine was entered)."""
    ordered = sorted(positions, key=_order)
    if len(ordered) == 1:
        p = ordered[0]
        if p.kind == "unknown":
            return unknown(Kind.CURRENT_UNKNOWN, name, line, detail=rhs, inner=p.cause)
        label = f"{rhs} at line {line}" if p.kind == "entry" else p.label
        return replace(p, label=label, line=line, where=f"assigned {rhs} at line {line}"
                       + (f" ({p.text()})" if p.kind != "entry" else ""))
    unknowns = [p for p in ordered if p.kind == "unknown"]
    if unknowns:  # the first path's cause: lifting it shows the others
        return unknown(Kind.CURRENT_UNKNOWN, name, line, detail=rhs, inner=unknowns[0].cause)
    return unknown(Kind.CURRENT_DIFFERS, name, line, detail=rhs)


def _at_entry(value: Pos | None, entry: frozenset, routine: str) -> Pos | None:
    """A target variable's value where it is ENTRY (``x = $AXIS_ACT`` before any motion): the
    one position the routine is entered at, else unknown with why."""
    if value is None or value.kind != "entry":
        return value
    if len(entry) == 1 and (p := next(iter(_entry_shifted(entry, value)))).kind != "unknown":
        return replace(p, label=f"{p.label} (where {routine}() is entered)")
    if len(entry) == 1:
        return next(iter(_entry_shifted(entry, value)))
    unknowns = sorted((p for p in entry if p.kind == "unknown"), key=_order)
    if unknowns:
        return unknowns[0]
    return unknown(Kind.CURRENT_DIFFERS, value.label, value.line, detail="its entry")


def _entry_text(cause: Cause, state: State, routine: str, first: bool = True) -> str:
    """An unknown entry, said from the motion's routine (``first``: no motion is before it in
    the routine's text)."""
    name = cause.subject
    if name != routine:
        return (f"reached from the start of {name}() without a motion, and no call in the tree says "
                f"where the robot is when {name}() starts")
    if state.positions == frozenset({ENTRY}):
        if first:
            return f"first motion of routine {name}"
        return (f"the robot is where routine {name} was entered: no motion on the paths before it moves "
                "it away")
    return f"a path from the start of routine {name} reaches it without a motion"


def decide(motion: Motion, state: State, entry: frozenset, routine: str, first: bool = True) -> StartInfo:
    """The StartInfo of ``motion`` from its in-state; never guesses between disagreeing paths.
    ``causes`` holds every cause on the paths to it (each armed interrupt, each unknown)."""
    flagged = motion.flag.options.get("start") if motion.flag else None
    if flagged:
        return StartInfo(True, point=flagged, from_flag=True, reason=f"named by ;@krlopt start={flagged}",
                         label=flagged)
    conc = union(*(_entry_shifted(entry, p) if p.kind == "entry" else {p} for p in state.positions))
    if not conc:
        return StartInfo(False, reason=DEAD)
    ordered = sorted(conc, key=_order)
    known = [p for p in ordered if p.kind != "unknown"]
    unknowns = [p for p in ordered if p.kind == "unknown"]
    candidates = [p.label for p in known]
    armed = sorted(state.armed, key=Armed.order)
    causes = tuple(dict.fromkeys([a.why for a in armed] + [p.cause for p in unknowns]))
    if armed:
        return StartInfo(False, candidates=candidates if len(known) > 1 else [], reason=armed[0].text(),
                         causes=causes)
    if unknowns:
        reasons = [_entry_text(p.cause, state, routine, first) if p.cause.kind is Kind.ENTRY else p.text()
                   for p in unknowns]
        reason = "; ".join(dict.fromkeys(reasons))
        if known:
            reason += "; other paths: " + ", ".join(p.text() for p in known)
        return StartInfo(False, reason=reason, candidates=candidates, causes=causes)
    if len(known) == 1:
        p = known[0]
        return StartInfo(True, point=p.ref or None, literal=p.literal, reason=p.text(), line=p.line,
                         scope=p.scope, edits=p.edits, label=p.label, relative=p.rel, composed=p.ops)
    return StartInfo(False, reason="paths disagree: " + ", ".join(_text_with_frame(p, known) for p in known),
                     candidates=candidates)


def _text_with_frame(p: Pos, known: list) -> str:
    """``p`` for people, with its tool and base when another path reaches it under others."""
    bare = replace(p, frame="")
    if p.frame and sum(replace(q, frame="") == bare for q in known) > 1:
        return f"{p.text()} ({p.frame})"
    return p.text()


def decide_speed(speeds: frozenset, entry: frozenset) -> SpeedInfo:
    """The PTP speed in force at a motion from the speeds on its paths (ENTRY: its routine's
    entry speeds); known only when every path agrees."""
    conc = sorted(compose_speeds(speeds, entry), key=_order)
    unknowns = [p for p in conc if p.kind == "unknown"]
    if unknowns:
        texts = dict.fromkeys(p.text() for p in unknowns)
        return SpeedInfo(False, reason="speed not known: " + "; ".join(texts),
                         causes=tuple(dict.fromkeys(p.cause for p in unknowns)))
    values = {None if p.key == "DEFAULT" else min([100.0, *(v for _, v in p.edits if v > 0)]): p
              for p in conc}
    if len(values) > 1:
        return SpeedInfo(False, reason="speed not known: paths set different speeds: " + ", ".join(
            ("the default" if v is None else f"VEL {v:g} %") + (f" {p.where}" if p.where else "")
            for v, p in values.items()))
    if not values:
        return SpeedInfo(True)
    [(vel, p)] = values.items()
    return SpeedInfo(True, vel, f"VEL {vel:g} % {p.where}".strip() if vel is not None else "")


def reanalyse_with_dat(program: Program) -> None:
    """Analyse ``program`` again once its .dat is read when the data changes a motion's
    frame_key (an FDAT's TOOL_NO/BASE_NO, a target declared E6AXIS): parse_src analyses without it."""
    if program.dat is not None and motion_frames(program) != motion_frames(replace(program, dat=None)):
        analyse_program(program)


def analyse_program(program: Program, tree=None) -> None:
    """Set ``Motion.start`` for every motion of ``program``; with ``tree`` (a TreeIndex) calls
    into other files, global points and entries from call sites across the tree count."""
    mid = module_id(program)
    if tree is not None and mid in tree.modules:
        mod = Module(mid, program.name, program.routines, tree.local_points.get(mid), tree.global_point_names,
                     motion_frames(program, tree_finder(tree, program)))
        engine = Engine([mod], in_tree=True, known=tree.flow)
        engine.analyse(engine.entries())
        apply_move_facts(program, tree.flow.hints)
        return
    engine = Engine([Module(mid, program.name, program.routines, frames=motion_frames(program))])
    engine.analyse(engine.entries())
