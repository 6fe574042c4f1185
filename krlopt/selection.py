"""Which motions of a program krlopt works on (the same rule for optimize, scan and review)."""

from __future__ import annotations

from .emit import existing_via, is_via
from .krl.model import Motion, Program

SKIP_REASON = "flagged ;@krlopt skip: left as it is"


def skipped_by_flag(program: Program) -> list[Motion]:
    """The motions a ``;@krlopt skip`` flag leaves alone (listed as skipped, never worked on)."""
    return [m for m in program.motions if not is_via(m) and m.flag is not None and m.flag.error is None
            and m.flag.options.get("skip") == "true"]


def selected_motions(program: Program, all_ptp: bool, written_only: bool = False) -> list[Motion]:
    """The motions to work on: flagged ones (not ``skip``), with ``all_ptp`` every PTP as well,
    or with ``written_only`` the flagged ones and those krlopt already gave a via point; never
    krlopt's via points themselves (they are part of the move after them)."""
    chosen = []
    for motion in program.motions:
        if is_via(motion):
            continue
        if written_only:
            if existing_via(program, motion) is not None or motion.flag is not None:
                chosen.append(motion)
            continue
        flag = motion.flag
        if flag is not None and flag.options.get("skip") == "true":  # the flag parser writes true/false
            continue
        if flag is not None or (all_ptp and motion.is_ptp):
            chosen.append(motion)
    return chosen
