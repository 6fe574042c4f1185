"""Start analysis: is a motion's start the previous motion's target in straight-line code?

Events of one routine come in document order as tuples ``(kind, text, line, ...)`` with kind
``start`` (routine head), ``motion`` (text is the Motion), ``block`` (IF/ELSE/ENDIF/CASE/FOR/...
keyword lines), ``label``, ``goto``, ``jump`` (RETURN/EXIT/...), ``call`` and ``other``
(assignments: they do not move the robot). WAIT, INTERRUPT declarations, TRIGGER and HALT
never reach this module: they keep the start known.
"""

from __future__ import annotations

import re

from .model import Motion, Routine, StartInfo

_SIMPLE_NAME = re.compile(r"[$A-Za-z_][\w$]*")
# Calls that never move the robot (the inline-form helpers of the KUKA BAS package).
NON_MOVING_CALLS = {"BAS"}


def _keyword(text: str) -> str:
    return (text.split() or ["?"])[0].upper()


def analyse_starts(routine: Routine, events: list) -> None:
    """Set ``Motion.start`` for every motion of ``routine`` from its ``events``."""
    prev: Motion | None = None
    reason = f"first motion of routine {routine.name}"
    for event in events:
        kind, text, line = event[0], event[1], event[2]
        if kind == "start":
            prev, reason = None, f"first motion of routine {routine.name}"
        elif kind == "motion":
            motion: Motion = text
            flagged = motion.flag.options.get("start") if motion.flag else None
            if flagged:
                motion.start = StartInfo(True, point=flagged, from_flag=True,
                                         reason=f"named by ;@krlopt start={flagged}")
            elif prev is not None:
                motion.start = StartInfo(True, point=prev.target, literal=prev.target_literal,
                                         reason=f"previous motion at line {prev.line}")
            else:
                motion.start = StartInfo(False, reason=reason)
            if motion.kind.endswith("_REL"):
                prev, reason = None, f"after a relative move at line {motion.line}"
            elif motion.target_literal is not None or _SIMPLE_NAME.fullmatch(motion.target or ""):
                prev = motion
            else:
                prev, reason = None, f"after a move to the expression {motion.target!r} at line {motion.line}"
        elif kind == "call":
            name = re.match(r"[$\w]+", text).group(0)
            if name.upper() not in NON_MOVING_CALLS:
                prev, reason = None, f"after CALL {name}() at line {line}"
        elif kind == "block":
            prev, reason = None, f"after {_keyword(text)} at line {line}"
        elif kind == "label":
            prev, reason = None, f"after label {text.rstrip(':').strip()} at line {line}"
        elif kind in ("goto", "jump"):
            prev, reason = None, f"after {_keyword(text)} at line {line}"
