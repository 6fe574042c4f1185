"""The check after commissioning: did each via point keep its promise on the robot?

For every via point krlopt wrote into the programs of OUT, the flagged move is found in ORIG
(the programs' motions, less the via points, are the same in both, in order), both versions
are forecast as optimize forecast them (:func:`krlopt.measure.program.forecast`), and both are
found in the recordings: BEFORE (ORIG running) and AFTER (OUT running), by module and line of
the motion info where the recordings have it, else by pose (start and end within a tolerance).
In AFTER the move runs from the via's start to the move's end. A move that runs several times
is averaged over its runs.

The verdict: the via point is "kept" when the measured time change is within its budget,
max(time tolerance x the measured original duration, the move's slack), else "revert". Before
that, the after recording's run must have gone through the via point OUT holds, by its axis
positions (:mod:`krlopt.measure.via_pose`): a recording of another via point of the same name
and line is "re-record", not judged.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import KrlDataError
from .compare import POSE_TOLERANCE_DEG
from .measure import Measurement

REPORT_KIND = "krlopt check"
# the verdicts: the via point kept its promise, or not; or the recordings cannot tell
KEPT, REVERT, NOT_RECORDED, RE_RECORD = "kept", "revert", "not recorded", "re-record"
ENERGY_MODEL = "dc-bus"


@dataclass
class Measured:
    """A move as recorded: mean duration [s] and energy [J] over ``runs`` runs (energy None:
    no torques), how it was found."""

    duration_s: float
    energy_j: float | None
    runs: int
    matched_by: str
    samples: tuple[int, int] | None = None  # the first run's first and last sample in the recording


@dataclass
class CheckedMove:
    """One via point: forecast and measured figures before and after, the budget and verdict."""

    file: str  # the program, relative to OUT
    module: str
    via_point: str
    via_line: int  # in OUT
    line: int  # the move's line in OUT
    orig_line: int  # the move's line in ORIG
    target: str | None
    forecast_before_s: float
    forecast_after_s: float
    forecast_before_j: float
    forecast_after_j: float
    budget_s: float | None = None
    # how the forecast durations are timed (krlopt.motion.timing): to standstill, or, where the
    # move's end blends into a motion optimize knows, until that motion starts
    forecast_duration_kind: str = "to_standstill"
    # [min, max] over the controller variants the forecast ran in (None: the default model alone)
    forecast_change_range_s: list[float] | None = None
    forecast_saving_range_j: list[float] | None = None
    variants: list[str] | None = None
    before: Measured | None = None
    after: Measured | None = None
    verdict: str = NOT_RECORDED
    reason: str = ""
    # the after recording's run against OUT's via point (krlopt.measure.via_pose.ViaPoseCheck)
    via_pose: dict | None = None

    @property
    def forecast_change_s(self) -> float:
        return self.forecast_after_s - self.forecast_before_s

    @property
    def forecast_saving_j(self) -> float:
        return self.forecast_before_j - self.forecast_after_j

    @property
    def measured_change_s(self) -> float | None:
        if self.before is None or self.after is None:
            return None
        return self.after.duration_s - self.before.duration_s

    @property
    def measured_saving_j(self) -> float | None:
        if self.before is None or self.after is None or None in (self.before.energy_j, self.after.energy_j):
            return None
        return self.before.energy_j - self.after.energy_j

    def to_dict(self) -> dict:
        data = asdict(self)
        data.update(forecast_change_s=self.forecast_change_s, forecast_saving_j=self.forecast_saving_j,
                    measured_change_s=self.measured_change_s, measured_saving_j=self.measured_saving_j)
        return data


@dataclass
class CheckReport:
    before: str
    after: str
    orig: str
    out: str
    moves: list[CheckedMove]
    time_tolerance: float
    warnings: list[str] = field(default_factory=list)

    @property
    def to_revert(self) -> list[CheckedMove]:
        return [m for m in self.moves if m.verdict == REVERT]

    def to_dict(self) -> dict:
        return {"report": REPORT_KIND, "before": self.before, "after": self.after, "orig": self.orig,
                "out": self.out, "time_tolerance": self.time_tolerance, "energy_model": ENERGY_MODEL,
                "moves": [m.to_dict() for m in self.moves],
                "revert": [{"file": m.file, "via_point": m.via_point, "line": m.line}
                           for m in self.to_revert],
                "warnings": list(self.warnings)}


def _module_name(text: str | None) -> str:
    return "" if not text else Path(str(text).strip().replace("\\", "/")).stem.upper()


def motion_lines(motion) -> set[int]:
    """The lines a recording may name for ``motion``: its statement's, or any of its inline form's."""
    return {motion.line, *range(motion.block.line, motion.block.end_line + 1)}


def _runs_by_line(measurement: Measurement, module: str, lines: list[set[int]]) -> list[tuple[int, int]]:
    """(first, last) move indices where the motions on ``lines`` (one set per motion) run in
    that order, of ``module``."""
    moves = measurement.moves
    found = []
    for i in range(len(moves) - len(lines) + 1):
        if all(moves[i + k].line in lines[k] and _module_name(moves[i + k].module) == module
               for k in range(len(lines))):
            found.append((i, i + len(lines) - 1))
    return found


def _runs_by_pose(measurement: Measurement, start, end, tolerance: float) -> list[tuple[int, int]]:
    """(first, last) where a move starts at ``start`` and it or the next one ends at ``end``."""
    moves = measurement.moves
    found = []
    for i, m in enumerate(moves):
        if not m.is_move or float(np.abs(m.start_deg - start).max()) > tolerance:
            continue
        for j in (i, i + 1):
            if j < len(moves) and float(np.abs(moves[j].end_deg - end).max()) <= tolerance:
                found.append((i, j))
                break
    return found


def measured(measurement: Measurement, module: str, lines: list[set[int]], start, end,
             tolerance: float = POSE_TOLERANCE_DEG) -> Measured | None:
    """The move on ``lines`` (the via's and the move's, or the move's: :func:`motion_lines`) of
    ``module`` in a recording, else the one that starts at ``start`` and ends at ``end``."""
    runs, how = _runs_by_line(measurement, module, lines), "motion info"
    if not runs:
        runs, how = _runs_by_pose(measurement, np.asarray(start), np.asarray(end), tolerance), "pose"
    if not runs:
        return None
    moves = measurement.moves
    durations = [moves[j].end_s - moves[i].start_s for i, j in runs]
    has_energy = bool(measurement.torque_axes)
    energies = [sum(moves[k].energy_j[ENERGY_MODEL] for k in range(i, j + 1)) for i, j in runs]
    first, last = moves[runs[0][0]].first, moves[runs[0][1]].last
    return Measured(float(np.mean(durations)), float(np.mean(energies)) if has_energy else None,
                    len(runs), how, (int(first), int(last)))


def via_pose(measurement: Measurement, samples: tuple[int, int], written_after, robot,
             forecast_q_deg=None, via_point: str = ""):
    """Whether the recorded run (``samples``) went through the via point OUT holds, by its axis
    positions (:mod:`krlopt.measure.via_pose`), not by the name or line it was matched by."""
    from ..motion.base import VIA_APPROX
    from ..motion.controller import motion_parameters
    from ..robot.description import load_robot
    from .axis_segment import standstill_tolerance
    from .via_pose import via_pose_check

    desc = robot if hasattr(robot, "raw") else load_robot(robot)
    recorded = np.degrees(measurement.signals.q_rad[samples[0]:samples[1] + 1])
    noise = standstill_tolerance(recorded, motion_parameters(desc).standstill_tolerance_deg)
    context = written_after.context
    return via_pose_check(recorded, written_after.start, written_after.via,
                          written_after.via_approx or VIA_APPROX, desc, via_point=via_point,
                          forecast_deg=forecast_q_deg, noise_deg=noise, tool=context.tool,
                          tool_known=context.problem is None)


def blended_without_motion_info(measurement: Measurement, run, written, next_motion) -> str | None:
    """Why a move whose end blends into the next motion cannot be found in a recording without
    motion info (None: it has motion info, or the move's end does not blend into a known motion).

    Without a standstill between them the two motions are one recorded move, and the axis
    positions do not tell where the next one starts: the blend superposes both motions, so the
    path leaves the move's straight line only as the next motion picks up speed, later than it
    starts by a time that depends on the next motion's direction and profile (none at all when it
    goes on in the move's direction). That error would differ between the original and the
    rewritten move, which approach the end from different directions, and a via point's time
    budget is a few hundredths of a second: splitting by pose is not sound, so check does not."""
    from ..motion.timing import TO_NEXT_MOTION, blend_text, duration_kind

    if duration_kind(run) != TO_NEXT_MOTION or any(m.info is not None for m in measurement.moves):
        return None
    label = getattr(next_motion, "label", None) or "the next motion"
    return (f"its end blends ({blend_text(written.approx)}) into {label}, and {measurement.path} has no "
            "motion info (a CSV/RSI log, or KUKA.Trace without _PROG.TXT): the two motions are one "
            "recorded move, and where the next one starts (the forecast's end of this move) is not in the "
            "axis positions; record it with KUKA.Trace and its _PROG.TXT: the next motion's START event "
            "times it")


def via_moves(orig: Path, out: Path):
    """(relative path, ORIG .src, OUT .src, via point, the move in OUT, the move in ORIG) for
    every via point krlopt wrote in OUT."""
    from ..emit.revert import via_points
    from ..krl.parse import parse_program

    outs = [out] if out.is_file() else sorted(p for p in out.rglob("*") if p.is_file()
                                              and p.suffix.lower() == ".src")
    for out_src in outs:
        rel = Path(out_src.name) if out.is_file() else out_src.relative_to(out)
        program = parse_program(out_src)
        vias = via_points(program, strict=False)
        if not vias:
            continue
        orig_src = orig if orig.is_file() else _matching(orig, rel)
        if orig_src is None:
            raise KrlDataError(f"{rel} has no original in {orig}", out_src)
        original = parse_program(orig_src)
        via_ids = {id(v.motion) for v in vias}
        kept = [m for m in program.motions if id(m) not in via_ids]
        if len(kept) != len(original.motions):
            raise KrlDataError(f"{len(kept)} motions besides krlopt's via points, the original {orig_src} "
                               f"has {len(original.motions)}: not the program optimize wrote from it",
                               out_src)
        index = {id(m): k for k, m in enumerate(kept)}
        for via in vias:
            yield rel, orig_src, out_src, via, via.following, original.motions[index[id(via.following)]]


def _matching(folder: Path, rel: Path) -> Path | None:
    direct = folder / rel
    if direct.is_file():
        return direct
    key = rel.as_posix().lower()
    return next((p for p in folder.rglob("*")
                 if p.is_file() and p.relative_to(folder).as_posix().lower() == key), None)


def _forecast_ranges(checked: CheckedMove, written_before, written_after, robot, names,
                     next_motions=(None, None)) -> None:
    """The forecast's time change and saving [min, max] over the controller variants."""
    from ..motion.timing import move_duration
    from ..motion.variants import motion_variants
    from ..robot.description import load_robot
    from .program import forecast

    variants = motion_variants(robot if hasattr(robot, "raw") else load_robot(robot), names)
    if len(variants) < 2:
        return
    changes, savings = [checked.forecast_change_s], [checked.forecast_saving_j]
    for v in variants[1:]:
        fb = forecast(written_before, v.desc, next_motion=next_motions[0])
        fa = forecast(written_after, v.desc, next_motion=next_motions[1])
        changes.append(float(move_duration(fa) - move_duration(fb)))
        savings.append(float(fb.energies[ENERGY_MODEL] - fa.energies[ENERGY_MODEL]))
    checked.forecast_change_range_s = [min(changes), max(changes)]
    checked.forecast_saving_range_j = [min(savings), max(savings)]
    checked.variants = [v.name for v in variants]


def check(before: Measurement, after: Measurement, orig: Path, out: Path, *, robot=None,
          time_tolerance: float = 0.02, slack_s: float = 0.0,
          pose_tolerance: float = POSE_TOLERANCE_DEG, nominal: bool = False,
          variants=None) -> CheckReport:
    """Forecast and measured figures of every via point of OUT, with a verdict each.

    The forecast is the default controller model's; unless ``nominal``, the move also carries the
    range of the forecast over the controller variants (``variants``: names, None for the set), as
    optimize reports it."""
    from ..motion.timing import duration_kind, move_duration
    from .program import forecast, program_move_next

    orig_root = orig if orig.is_dir() else orig.parent
    out_root = out if out.is_dir() else out.parent
    warnings = list(before.warnings) + list(after.warnings)
    moves = []
    for rel, orig_src, out_src, via, move_out, move_orig in via_moves(orig, out):
        written_before, next_before = program_move_next(orig_src, move_orig.line, robot, orig_root)
        written_after, next_after = program_move_next(out_src, move_out.line, robot, out_root)
        fb = forecast(written_before, robot, next_motion=next_before)
        fa = forecast(written_after, robot, next_motion=next_after)
        module = Path(out_src).stem.upper()
        checked = CheckedMove(rel.as_posix(), module, "X" + via.name, via.line, move_out.line, move_orig.line,
                              move_out.target, move_duration(fb), move_duration(fa),
                              float(fb.energies[ENERGY_MODEL]), float(fa.energies[ENERGY_MODEL]),
                              forecast_duration_kind=duration_kind(fb))
        checked.before = measured(before, module, [motion_lines(move_orig)], written_before.start,
                                  written_before.end, pose_tolerance)
        checked.after = measured(after, module, [motion_lines(via.motion), motion_lines(move_out)],
                                 written_after.start, written_after.end, pose_tolerance)
        other_via = None
        if checked.after is not None and checked.after.samples is not None:
            pose = via_pose(after, checked.after.samples, written_after, robot, fa.q, checked.via_point)
            checked.via_pose = pose.to_dict()
            if not pose.ok:
                checked.after = None  # the figures are another via point's
                other_via = pose.reason()
        flag = move_orig.flag.options if move_orig.flag is not None else {}
        slack = float(flag.get("slack", slack_s))
        missing = [name for name, m in (("before", checked.before), ("after", checked.after)) if m is None]
        if other_via:
            checked.verdict, checked.reason = RE_RECORD, other_via
        elif missing:
            checked.reason = f"not found in the {' and '.join(missing)} recording (by line or by pose)"
            sides = (("before", before, fb, written_before, next_before),
                     ("after", after, fa, written_after, next_after))
            unsplit = [why for name, rec, run, written, nxt in sides
                       if name in missing and (why := blended_without_motion_info(rec, run, written, nxt))]
            if unsplit:
                checked.reason += ": " + "; ".join(unsplit)
        else:
            budget = max(time_tolerance * checked.before.duration_s, slack)
            checked.budget_s = budget
            change = checked.measured_change_s
            if change > budget:
                checked.verdict = REVERT
                checked.reason = f"costs {change:+.3f} s, over the {budget:.3f} s tolerance: revert"
            else:
                checked.verdict = KEPT
                checked.reason = f"{change:+.3f} s, within the {budget:.3f} s tolerance"
        if not nominal:
            _forecast_ranges(checked, written_before, written_after, robot, variants,
                             (next_before, next_after))
        moves.append(checked)
    if not moves:
        warnings.append(f"{out}: no via point krlopt wrote")
    return CheckReport(str(before.path), str(after.path), str(orig), str(out), moves, time_tolerance,
                       warnings)
