"""Energy per recorded move: read -> signals -> segments -> energies in every model."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..motion.energy import all_energies, per_axis_breakdown
from .axis_segment import (
    STANDSTILL_DEG,
    AxisMove,
    segment_by_events,
    segment_by_motion,
    standstill_note,
    timed_runs,
)
from .read import Trace
from .segment import Segmentation, segment
from .signal import DEFAULT_CUTOFF_HZ, DEFAULT_ORDER, Signals, process
from .timing import infer_override, timing_check, tolerance_s
from .trace import MotionInfo, TraceRecording

END_MATCH_S = 0.5  # an END event this close to a move's end names the move


@dataclass
class MeasuredMove:
    """One move found in a trace; ``first``/``last`` are sample indices (inclusive).

    Energies [J] per model (``dc-bus``, ``per-axis``, ``regen``), ``energy_per_axis_j`` (6,)
    each axis' positive work, ``peak_power_w`` the largest summed power, ``start_deg`` and
    ``end_deg`` (6,) the measured axis angles at the ends.
    """

    number: int
    first: int
    last: int
    start_s: float
    end_s: float
    energy_j: dict[str, float]
    energy_per_axis_j: np.ndarray
    peak_power_w: float
    start_deg: np.ndarray
    end_deg: np.ndarray
    info: MotionInfo | None = None  # the motion event of a KUKA.Trace recording
    override_pct: float | None = None  # the override it ran at, where known
    last_number: int | None = None  # a blended pair (a via and its move) joined: the second's number
    blended: bool = False  # KUKA.Trace: blended into the next motion or from the last (no standstill)
    override_source: str | None = None  # where ``override_pct`` came from

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def module(self) -> str | None:
        return None if self.info is None else self.info.module

    @property
    def line(self) -> int | None:
        return None if self.info is None else self.info.line

    @property
    def planned_duration_s(self) -> float | None:
        """ENDTIME - TIME of its motion event: the controller's plan at 100 % override."""
        return None if self.info is None else self.info.planned_duration_s

    @property
    def expected_duration_s(self) -> float | None:
        """The plan over the override (domain.md section 10, rule 1), where both are known."""
        plan = self.planned_duration_s
        if plan is None or not self.override_pct:
            return None
        return plan * 100.0 / self.override_pct

    @property
    def is_move(self) -> bool:
        """Whether anything moved: a "move" without travel, energy and power is none."""
        travel = float(np.abs(self.end_deg - self.start_deg).max())
        return self.duration_s > 0 and (travel > 0.01 or self.peak_power_w > 0 or
                                        any(v != 0 for v in self.energy_j.values()))

    def joined(self, other: MeasuredMove) -> MeasuredMove:
        """This move and the next one as one (a via point blended into its move)."""
        return MeasuredMove(
            number=self.number, first=self.first, last=other.last, start_s=self.start_s, end_s=other.end_s,
            energy_j={k: v + other.energy_j[k] for k, v in self.energy_j.items()},
            energy_per_axis_j=self.energy_per_axis_j + other.energy_per_axis_j,
            peak_power_w=max(self.peak_power_w, other.peak_power_w), start_deg=self.start_deg,
            end_deg=other.end_deg, info=other.info, override_pct=other.override_pct,
            last_number=other.number, override_source=other.override_source)

    @property
    def timing_error_s(self) -> float | None:
        """duration - plan / override (where the plan is known)."""
        expected = self.expected_duration_s
        return None if expected is None else self.duration_s - expected

    def to_dict(self) -> dict:
        info = self.info
        error = self.timing_error_s
        return {
            "move": self.number,
            "module": self.module,
            "line": self.line,
            "type": None if info is None else info.type,
            "point_name": None if info is None else info.point_name,
            "time_s": None if info is None else info.time_s,
            "planned_duration_s": self.planned_duration_s,
            "override_pct": self.override_pct,
            "override_source": self.override_source,
            "expected_duration_s": self.expected_duration_s,
            "timing_error_s": error,
            "within_tolerance": None if error is None else bool(abs(error) <= tolerance_s(
                self.expected_duration_s)),
            "blended": self.blended,
            "start_s": self.start_s,
            "end_s": self.end_s,
            "duration_s": self.duration_s,
            "samples": self.last - self.first + 1,
            "energy_j": dict(self.energy_j),
            "energy_per_axis_j": [float(v) for v in self.energy_per_axis_j],
            "peak_power_w": self.peak_power_w,
            "start_deg": [float(v) for v in self.start_deg],
            "end_deg": [float(v) for v in self.end_deg],
            "velocities_pct": _percent(info, "velocities_pct"),
            "accelerations_pct": _percent(info, "accelerations_pct"),
            "blending": None if info is None else info.blending,
        }


def _percent(info: MotionInfo | None, name: str) -> list[float] | None:
    values = None if info is None else getattr(info, name)
    return None if values is None else list(values)


@dataclass
class Measurement:
    """The moves of one trace plus what was done to the data on the way (``warnings``)."""

    path: str
    signals: Signals
    moves: list[MeasuredMove]
    settings: Segmentation
    warnings: list[str] = field(default_factory=list)
    segmented_by: str = "power"  # or "axis motion", "motion info"
    torque_axes: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 5, 6])
    recording: TraceRecording | None = None  # a KUKA.Trace recording's data
    timed_by: str | None = None  # KUKA.Trace: which angles time the moves
    assumptions: list[str] = field(default_factory=list)  # KUKA.Trace: what was assumed, where not recorded

    def to_dict(self) -> dict:
        rec = self.recording
        moves = [m.to_dict() for m in self.moves]
        return {
            "file": self.path,
            "format": "kuka-trace" if rec is not None else "table",
            "robot_type": None if rec is None else rec.robot_type,
            "files": None if rec is None else list(rec.files),
            "axis_sources": None if rec is None else list(rec.sources),
            "override_source": None if rec is None else rec.override_source,
            "segmented_by": self.segmented_by,
            "timed_by": self.timed_by,
            "torque_axes": list(self.torque_axes),
            "samples": len(self.signals.time_s),
            "step_s": self.signals.dt,
            "threshold_w": self.settings.threshold_w,
            "moves": moves,
            "timing_check": None if rec is None else timing_check(moves),
            "assumptions": list(self.assumptions),
            "warnings": list(self.warnings),
        }


def measure(
    trace: Trace,
    settings: Segmentation | None = None,
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
    standstill_deg: float = STANDSTILL_DEG,
) -> Measurement:
    """Find a table's moves by power (``settings``), time each by its axes as every recording is
    timed (:func:`~krlopt.measure.axis_segment.window_move`: onset to standstill within
    ``standstill_deg``), and give each move's energy over that time in every energy model."""
    settings = settings or Segmentation()
    signals = process(trace, cutoff_hz, order)
    warnings = []
    if trace.skipped:
        shown = ", ".join(str(n) for n in trace.skipped[:5]) + (", ..." if len(trace.skipped) > 5 else "")
        warnings.append(f"{trace.path}: skipped {len(trace.skipped)} unreadable line(s): {shown}")
    if signals.filled:
        warnings.append(f"{trace.path}: filled {signals.filled} missing sample(s) by interpolation")
    runs = segment(signals.power, signals.dt, settings, signals.qd)
    timed = timed_runs(signals.time_s, np.degrees(signals.q_rad), runs, standstill_deg)
    moves = [_measured_move(number, signals, m.first, m.last, m.start_s, m.end_s, None, (None, None))
             for number, m in enumerate(timed, start=1)]
    if not moves:
        warnings.append(f"{trace.path}: no move above {settings.threshold_w:g} W summed |power|")
    note = standstill_note(np.degrees(signals.q_rad), standstill_deg)
    return Measurement(trace.path, signals, moves, settings, warnings, assumptions=[note] if note else [])


def _measured_move(number: int, signals: Signals, first: int, last: int, start_s: float, end_s: float,
                   info: MotionInfo | None, override: tuple[float | None, str | None],
                   blended: bool = False) -> MeasuredMove:
    degrees = np.degrees(signals.q_rad)
    power = signals.power[first:last + 1]
    return MeasuredMove(
        number=number, first=int(first), last=int(last), start_s=float(start_s), end_s=float(end_s),
        energy_j=all_energies(power, signals.dt),
        energy_per_axis_j=per_axis_breakdown(power, signals.dt),
        peak_power_w=float(power.sum(axis=1).max()) if len(power) else 0.0,
        start_deg=degrees[first], end_deg=degrees[last], info=info, override_pct=override[0],
        override_source=override[1], blended=blended)


def measure_recording(
    recording: TraceRecording,
    settings: Segmentation | None = None,
    cutoff_hz: float = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
    override_pct: float | None = None,
    standstill_deg: float = STANDSTILL_DEG,
) -> Measurement:
    """The moves of a KUKA.Trace recording, segmented by its motion info (one move per START
    event) where it has some, else by axis motion; never by power. ``override_pct`` [%] is
    used where the recording carries no override (default 100)."""
    settings = settings or Segmentation()
    trace = recording.to_trace()
    signals = process(trace, cutoff_hz, order)
    warnings = list(recording.warnings)
    t = signals.time_s + recording.t[0]  # back on the trace's own time (the events' TIME)
    q_deg = np.degrees(signals.q_rad)
    timing = "actual axis angles"
    if recording.q_cmd_deg is not None and len(recording.q_cmd_deg) == len(q_deg):
        q_deg, timing = recording.q_cmd_deg, f"commanded axis angles ({recording.command_source})"
    assumptions = list(recording.assumptions)
    fallback = 100.0 if override_pct is None else override_pct
    if recording.override_pct is not None and override_pct is not None \
            and abs(recording.override_pct - override_pct) > 1e-6:
        warnings.append(f"{recording.prefix}: the recording carries override {recording.override_pct:g} % "
                        f"({recording.override_source}); --override {override_pct:g} is not used")
    unrecorded = recording.override_pct is None and not any(e.override_pct is not None
                                                            for e in recording.motion_info)
    inside = [e for e in recording.motion_info if t[0] - 1e-9 <= e.time_s <= t[-1] + 1e-9]
    if len(inside) < len(recording.motion_info):
        warnings.append(f"{recording.prefix}: {len(recording.motion_info) - len(inside)} of "
                        f"{len(recording.motion_info)} motion events lie outside the recorded "
                        f"{t[0]:.3f}-{t[-1]:.3f} s" + ("" if inside else "; moves found by axis motion"))
    starts = [e for e in inside if e.signal == "START"]
    ends = [e for e in inside if e.signal == "END"]
    found: list[tuple[AxisMove, MotionInfo | None]]
    if starts:
        segmented_by = "motion info"
        found = [(m, starts[m.event]) for m in segment_by_events(t, q_deg, [e.time_s for e in starts],
                                                                 standstill_deg)]
        idle = [f"line {e.line}" if e.line is not None else f"{e.time_s:.3f} s"
                for m, e in found if not m.moved]
        if idle:
            warnings.append(f"{recording.prefix}: no axis moved in the motion(s) at {', '.join(idle)}")
    else:
        segmented_by = "axis motion"
        moves = segment_by_motion(t, q_deg, np.degrees(signals.qd),
                                  rest_speed_deg_s=settings.rest_speed_deg_s,
                                  min_duration_s=settings.min_duration_s, standstill_deg=standstill_deg)
        found = [(m, _closest_end(m, ends)) for m in moves]
    moves_out = []
    for number, (m, info) in enumerate(found, start=1):
        override = _override(recording, info, m, fallback, override_pct)
        blended = m.blended_in or m.blended_out
        moves_out.append(_measured_move(number, signals, m.first, m.last, m.start_s, m.end_s, info,
                                        override, blended))
    if unrecorded:
        assumptions.append(_unrecorded_override(moves_out, fallback, override_pct))
    lag = _median_lag(moves_out)
    if lag is not None and not LAG_RANGE_S[0] <= lag <= LAG_RANGE_S[1]:
        warnings.append(f"{recording.prefix}: the motions start {lag * 1e3:+.0f} ms after their TIME "
                        "(median; 20-80 ms on a KR C4): PROG.TXT's times and the trace's time base may "
                        "not agree (a trigger offset?)")
    if any(m.blended for m in moves_out):
        assumptions.append("blended motions split where the drive takes up the next one: its START "
                           "TIME plus the lag TIME-to-motion of the run's first motion (no public "
                           "recording of a blend; the plan of a blended motion may end at its blend)")
    note = standstill_note(q_deg, standstill_deg)
    if note:
        assumptions.append(note)
    if segmented_by == "motion info":
        assumptions.append("PROG.TXT LINE taken as the line of the module's .src (1-based, folds "
                           "counted as written)")
    axes = recording.torque_axes
    if not axes:
        warnings.append(f"{recording.prefix}: no torque channel (GearTorq_Act<n>) recorded: timing only, "
                        "the energies are 0")
    elif len(axes) < 6:
        warnings.append(f"{recording.prefix}: torques recorded for axis {', '.join(map(str, axes))} only: "
                        "the energies cover those axes")
    if not moves_out:
        warnings.append(f"{recording.prefix}: no move found (no motion info and no axis faster than "
                        f"{settings.rest_speed_deg_s:g} deg/s)")
    return Measurement(recording.prefix, signals, moves_out, settings, warnings, segmented_by, axes,
                       recording, timing, assumptions)


LAG_RANGE_S = (-0.03, 0.3)  # the median TIME-to-motion lag outside this is warned about


def _median_lag(moves: list[MeasuredMove]) -> float | None:
    lags = [m.start_s - m.info.time_s for m in moves
            if m.info is not None and not m.blended and m.duration_s > 0]
    return float(np.median(lags)) if lags else None


def _unrecorded_override(moves: list[MeasuredMove], fallback: float, given: float | None) -> str:
    """The override where the recording carries none: ``--override``, else inferred from the
    moves (rule 1; their ``override_pct`` set), else 100 %; the sentence saying which."""
    head = "override not recorded (no $OV_PRO channel, no OVERRIDE key): "
    if given is not None:
        return head + f"{fallback:g} % from --override"
    inferred = infer_override(moves)
    if inferred is None:
        return head + f"{fallback:g} % assumed (give --override)"
    for m in moves:
        m.override_pct, m.override_source = inferred, "inferred from the moves"
    return head + (f"{inferred:g} % inferred from the moves (median of plan / (duration - 14 ms)); "
                   "the timing check then tests the moves' spread, not the override: give --override "
                   "to check that too")


def _override(recording: TraceRecording, info: MotionInfo | None, move: AxisMove, fallback: float,
              given: float | None) -> tuple[float, str]:
    """A move's override [%] and its source: the motion event's own, else the recording's
    channel over the move (or its header), else ``--override``, else 100."""
    if info is not None and info.override_pct is not None:
        return info.override_pct, "PROG.TXT motion info"
    start = info.time_s if info is not None else move.start_s
    value = recording.override_at(start, max(start, move.end_s))
    if value is not None:
        return value, recording.override_source or "recording"
    return fallback, "--override" if given is not None else "assumed"


def _closest_end(move: AxisMove, ends: list[MotionInfo]) -> MotionInfo | None:
    """The END event nearest the move's end (within END_MATCH_S), naming module and line."""
    if not ends:
        return None
    best = min(ends, key=lambda e: abs(e.time_s - move.end_s))
    return best if abs(best.time_s - move.end_s) <= END_MATCH_S else None
