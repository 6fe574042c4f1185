"""Why the flow analysis does not know a position: a small typed value, its text rendered from it.

The analysis (:mod:`krlopt.krl.flow`) decides on the ``kind`` of a cause, never on its text; the
project file (:mod:`krlopt.krl.hints`) and the ranked blockers name a cause by its ``root()``
(the call without source behind "after CALL a() at line 3: after CALL b() ...").
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Kind(Enum):
    ENTRY = "entry"  # where the robot is when the routine ``subject`` starts (its callers)
    NO_SOURCE = "no source"  # a call whose source is not in the tree
    NO_SOURCE_FUNCTION = "function without source"  # the same for a function in an expression
    BAS_ACTION = "BAS action"  # BAS(#subject) not known not to move
    NOT_ANALYSED = "not analysed"
    RECURSIVE = "recursive"
    NO_FIXPOINT = "no fixpoint"  # the analysis did not settle within its bound
    AFTER_CALL = "after call"  # ``inner`` is why the callee's end is not known
    VAR_DIFFERS = "assigned differently"
    VAR_INDEX = "variable index"
    FIELD_COMPUTED = "field computed"
    VALUE_UNREADABLE = "value unreadable"
    COMPUTED = "computed"
    SYSTEM_VALUE = "system value"
    CURRENT_UNKNOWN = "current position unknown"  # x = $AXIS_ACT where ``inner`` is why the robot's is
    CURRENT_DIFFERS = "current position differs"  # x = $AXIS_ACT where paths leave it at different points
    RELATIVE = "relative move"
    EXPRESSION_TARGET = "expression target"
    TARGET_UNKNOWN = "target unknown"  # a move to a variable whose value is ``inner``
    SYSTEM_TARGET = "system target"
    BRAKE = "brake"
    RESUMES = "resumes"  # a handler's RESUME: the program goes on after a call further up
    UNKNOWN_STATEMENT = "unknown statement"
    PASSED = "passed"  # a variable passed to a routine (IN/OUT)
    ASSIGNED_IN_CALL = "assigned in call"
    RESUME_LANDS = "resume lands"  # after a call an interrupt's handler RESUMEs to
    HANDLER_MOVES = "handler moves"  # why an interrupt matters: its handler moves the robot
    HANDLER_NEVER_RETURNS = "handler never returns"
    HANDLER_NO_SOURCE = "handler without source"
    NO_DECL = "no interrupt declaration"
    FACT = "fact"  # a fact of the project file (``detail``: its text, ``file``/``line``: the entry)
    PARSE_FAILED = "parse failed"  # a routine may be called from a file that does not parse
    SPEED_COMPUTED = "speed computed"  # BAS(#PTP_PARAMS, expr) / $VEL_AXIS[i] = expr


@dataclass(frozen=True)
class Cause:
    """One reason a position is not known: ``kind``, what it is about (``subject``: a routine,
    variable or statement), where (``file``: a module id or path, ``line``), ``detail`` for the
    text (an expression, "this file" / "the backup tree"), ``number`` (an interrupt) and
    ``inner``: the cause it wraps (a callee's, a variable's)."""

    kind: Kind
    subject: str = ""
    line: int | None = None
    file: str | None = None
    detail: str = ""
    number: int | None = None
    inner: Cause | None = None

    def root(self) -> Cause:
        """The innermost cause: what has to be settled to lift this one."""
        cause = self
        while cause.inner is not None and cause.kind in _WRAPS:
            cause = cause.inner
        return cause

    def text(self) -> str:
        return _RENDER[self.kind](self)


# kinds that only pass on their ``inner`` cause: lifting that lifts them
_WRAPS = (Kind.AFTER_CALL, Kind.TARGET_UNKNOWN, Kind.CURRENT_UNKNOWN, Kind.RELATIVE)
RESUMES_TEXT = "it ends with RESUME"


def _relative(c: Cause) -> str:
    head = f"after a relative move at line {c.line}"
    if c.detail == "from" and c.inner is not None:
        return f"{head} from a position not known: {c.inner.text()}"
    if c.detail == "from several":
        return f"{head} from positions that differ on the paths before it"
    if c.detail == "by" and c.inner is not None:
        return f"{head} by {c.subject}: {c.inner.text()}"
    if c.detail == "by":
        return f"{head} by {c.subject}, an offset known only at run time"
    if c.detail.startswith("more than"):
        return f"{head}: {c.detail} relative moves one after the other (a loop of them)"
    return head


def _call(c: Cause) -> str:
    return f"after CALL {c.subject}() at line {c.line}"


_RENDER = {
    Kind.ENTRY: lambda c: f"{c.subject}() is entered from a place the analysis does not know",
    Kind.NO_SOURCE: lambda c: f"{_call(c)}: its source is not in {c.detail} and it is not a KUKA call "
                              "known not to move",
    Kind.NO_SOURCE_FUNCTION: lambda c: f"after function {c.subject}() at line {c.line}: its source is not "
                                       f"in {c.detail} and it is not a KRL or KUKA function known not to "
                                       "move",
    Kind.BAS_ACTION: lambda c: f"after CALL {c.detail}() at line {c.line}: BAS with #{c.subject} is not in "
                               "the list of BAS actions that do not move",
    Kind.NOT_ANALYSED: lambda c: f"routine {c.subject} not analysed",
    Kind.RECURSIVE: lambda c: f"{c.subject}() is recursive",
    Kind.NO_FIXPOINT: lambda c: f"the analysis of {c.subject} did not settle within {c.detail} passes",
    Kind.AFTER_CALL: lambda c: f"{_call(c)}: {c.inner.text()}",
    Kind.VAR_DIFFERS: lambda c: f"{c.subject} is assigned differently on the paths before it",
    Kind.VAR_INDEX: lambda c: f"{c.subject}[...] is assigned at line {c.line} with a variable index",
    Kind.FIELD_COMPUTED: lambda c: f"{c.subject} is computed at line {c.line} ({c.detail})",
    Kind.VALUE_UNREADABLE: lambda c: f"{c.subject} is assigned at line {c.line} from {c.detail!r}",
    Kind.COMPUTED: lambda c: f"{c.subject} is computed at line {c.line} ({c.detail})",
    Kind.SYSTEM_VALUE: lambda c: f"{c.subject} is assigned {c.detail} at line {c.line}: known only on the "
                                 "controller",
    Kind.CURRENT_UNKNOWN: lambda c: f"{c.subject} is assigned {c.detail} at line {c.line}, where the robot's "
                                    f"position is not known: {c.inner.text()}",
    Kind.CURRENT_DIFFERS: lambda c: f"{c.subject} is assigned {c.detail} at line {c.line}, where the paths "
                                    "leave the robot at different points",
    Kind.RELATIVE: lambda c: _relative(c),
    Kind.EXPRESSION_TARGET: lambda c: f"after a move to the expression {c.subject!r} at line {c.line}",
    Kind.TARGET_UNKNOWN: lambda c: f"after a move to {c.subject} at line {c.line}: {c.inner.text()}",
    Kind.SYSTEM_TARGET: lambda c: f"after a move to the system variable {c.subject} at line {c.line}",
    Kind.BRAKE: lambda c: f"after BRAKE at line {c.line}: the robot stops wherever it is",
    Kind.RESUMES: lambda c: f"{RESUMES_TEXT} at line {c.line} (the robot: {c.detail}): the program goes on "
                            "after the call the interrupt stopped",
    Kind.UNKNOWN_STATEMENT: lambda c: f"after line {c.line}: {c.subject!r} is a statement the start "
                                      "analysis does not know (it may move the robot)",
    Kind.PASSED: lambda c: f"{c.subject} is passed to {c.detail}() at line {c.line}",
    Kind.ASSIGNED_IN_CALL: lambda c: f"{c.subject} is assigned in {c.detail}() (CALL at line {c.line})",
    Kind.RESUME_LANDS: lambda c: f"after CALL {c.detail}() at line {c.line}: interrupt {c.number} may stop "
                                 f"it, and its handler {c.subject}() RESUMEs here, the robot where the "
                                 "handler left it",
    Kind.HANDLER_MOVES: lambda c: f"it moves the robot and ends at {c.detail}",
    Kind.HANDLER_NEVER_RETURNS: lambda c: "it never returns",
    Kind.HANDLER_NO_SOURCE: lambda c: f"its source is not in {c.detail}",
    Kind.NO_DECL: lambda c: f"no INTERRUPT DECL {c.number} is in {c.detail}",
    Kind.FACT: lambda c: f"{c.file}:{c.line}: {c.detail}",
    Kind.SPEED_COMPUTED: lambda c: f"the speed is set at line {c.line} by {c.subject}, computed on the "
                                   "controller",
    Kind.PARSE_FAILED: lambda c: f"{c.subject}() may be called from {c.file}, which does not parse "
                                 f"({c.detail}): where it is entered from there is not known",
}


@dataclass(frozen=True)
class Armed:
    """A moving interrupt switched on: its number, handler (``""`` when no declaration is seen),
    the line of its INTERRUPT ON (``routine``: the routine of that line when it is not the one
    the move is in) and why it matters (a :class:`Cause` of a HANDLER_* / NO_DECL / RESUMES kind)."""

    number: int
    handler: str
    line: int
    why: Cause
    routine: str | None = None

    @property
    def where(self) -> str:
        return f"{self.line}" if self.routine is None else f"{self.line} of {self.routine}()"

    def seen_from(self, routine: str) -> Armed:
        """This interrupt seen from another routine: its INTERRUPT ON line names where it is."""
        if self.routine is not None:
            return self
        return Armed(self.number, self.handler, self.line, self.why, routine)

    def order(self) -> tuple:
        return (self.number, self.handler, self.where, self.why.text())

    def text(self) -> str:
        what = f"its handler {self.handler}()" if self.handler else "its handler"
        return (f"interrupt {self.number} is on (INTERRUPT ON at line {self.where}) and {what} may fire "
                f"before this move: {self.why.text()}")
