"""What a move's duration is: to standstill, or until the next motion starts (#25, domain.md §8).

A move whose end is an exact stop lasts from its start to standstill at its target (the
setpoint filter's tail included): ``SampledMotion.duration_s``. A move whose end is
approximated (C_PTP, C_DIS, C_VEL) into a motion the controller's advance run reaches lasts
until that next motion starts: the blend's switch time, where the controller advances to the
next segment (later by a speed-limited blend's delay, ``blend_within_speed_limits``). That is
what the takt sees: the next motion's start moves by exactly that much.

When the end is approximated but krlopt cannot tell which motion comes next (a branch, a call,
a statement that may stop the advance run and so cancel the blend), the move is timed to
standstill, and a via point must keep the time budget timed both ways
(:class:`~krlopt.optimize.limits.TimeBudget`'s ``max_next_start_s``): neither change is an
upper bound of the other (a via that shortens the last segment moves its blend's start less
than its standstill when "not before the middle" decides, and the other way round), so the
conservative rule holds both.
"""

from __future__ import annotations

TO_STANDSTILL = "to_standstill"
TO_NEXT_MOTION = "to_next_motion"
DURATION_KINDS = (TO_STANDSTILL, TO_NEXT_MOTION)


def next_start_s(run) -> float | None:
    """When the next motion starts [s] after a run whose last segment blends (known next motion
    or not), or None (an exact stop, a motion model that does not blend)."""
    value = run.info.get("next_start_s")
    return None if value is None else float(value)


def duration_kind(run) -> str:
    """:data:`TO_NEXT_MOTION` when the run ends blended into a known next motion, else
    :data:`TO_STANDSTILL`."""
    return TO_NEXT_MOTION if run.info.get("next_known") and next_start_s(run) is not None else TO_STANDSTILL


def move_duration(run) -> float:
    """The move's duration [s] (a :class:`~krlopt.motion.base.SampledMotion`): until the next motion
    starts when its end blends into a known one, else to standstill (``duration_s``)."""
    return next_start_s(run) if duration_kind(run) == TO_NEXT_MOTION else float(run.duration_s)


def blended_unknown(run) -> bool:
    """True when the run's end blends but the next motion is not known (timed both ways)."""
    return next_start_s(run) is not None and not run.info.get("next_known")


def duration_note(approx, kind: str, next_label: str | None = None) -> str:
    """How a move's durations are timed, for the reason and the table's notes."""
    if kind == TO_NEXT_MOTION:
        return f"durations until the next motion starts ({blend_text(approx)} into {next_label})"
    if approx is not None and approx.blends:
        return (f"durations to standstill: the end blends ({blend_text(approx)}) but the next motion is not "
                f"known{f' ({next_label})' if next_label else ''}; the via point also keeps the time "
                "budget timed to the blend's start")
    return "durations to standstill (exact stop)"


def blend_text(approx) -> str:
    """How KRL writes an approximation: `C_DIS 500 mm`, `C_PTP 50 %`, `C_VEL 80 %`."""
    unit = {"cdis": " mm", "cptp": " %", "cvel": " %"}.get(approx.mode, "")
    return f"C_{approx.mode[1:].upper()} {approx.value:g}{unit}"
