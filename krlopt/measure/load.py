"""One entry for every recording format: CSV, RSI log or KUKA.Trace, told apart by content."""

from __future__ import annotations

from pathlib import Path

from ..errors import KrlDataError
from .measure import Measurement, measure, measure_recording
from .read import read_trace as read_table
from .segment import Segmentation
from .signal import DEFAULT_CUTOFF_HZ, DEFAULT_ORDER
from .trace import is_diadem_header, is_trace_path, read_trace, robot_type_mismatch


def _krl_dat(path: Path) -> bool:
    return path.suffix.lower() == ".dat" and path.is_file() and not is_diadem_header(path)


def load_measurement(path: str | Path, settings: Segmentation | None = None, *,
                     cutoff_hz: float = DEFAULT_CUTOFF_HZ, order: int = DEFAULT_ORDER, robot=None,
                     override_pct: float | None = None, **table_options) -> Measurement:
    """The moves of the recording at ``path``. A KUKA.Trace recording (any of its files or its
    prefix) is read with the gear ratios of ``robot`` and its ROBOT TYPE checked against it (a
    mismatch is a warning: timing and measured energies need no robot model). Every format's
    moves are timed alike, to standstill within the standstill tolerance of ``robot``'s
    controller model (:mod:`krlopt.measure.axis_segment`)."""
    from ..motion.controller import motion_parameters
    from ..robot.description import load_robot

    p = Path(path)
    desc = load_robot(robot)
    standstill_deg = motion_parameters(desc).standstill_tolerance_deg
    if _krl_dat(p):
        first = p.read_bytes()[:60].decode("latin-1").splitlines()[:1]
        raise KrlDataError(f"a KRL data file (first line {first[0] if first else ''!r}), not a recording: "
                           "a KUKA.Trace header starts with DIAEXTENDED", p, 1)
    if is_trace_path(p):
        recording = read_trace(p, robot=desc)
        result = measure_recording(recording, settings, cutoff_hz, order, override_pct, standstill_deg)
        mismatch = robot_type_mismatch(recording, desc)
        if mismatch:
            result.warnings.insert(0, f"{recording.prefix}: {mismatch}; the gear ratios are the "
                                      "description's")
        return result
    return measure(read_table(p, **table_options), settings, cutoff_hz=cutoff_hz, order=order,
                   standstill_deg=standstill_deg)
