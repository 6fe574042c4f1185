"""Write a recording in KUKA.Trace's format (domain.md section 10), for tests and samples.

:func:`write_trace` resamples axis angles and torques given on any time base onto the
KRCIpo module (12 ms: ``AxisPos_Act1..6`` in rad with factor 57.29578, ``GearTorq_Act<n>``
for the axes that have torques) and, optionally, the NextGenDrive modules (4 ms, motor side:
``Istposition`` relative to the trace start in 1e-6 motor degrees through the gear ratio),
and writes the motion events as ``_PROG.TXT``. The files are what :func:`read_trace` reads;
its options make the variants a real controller writes (CRLF, other channel orders, extra
channels, missing drives) so the reader can be tested on them.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from datetime import datetime
from pathlib import Path

import numpy as np

from ..emit.write import write_atomic
from .trace import (
    AXES,
    DRIVE_MODULE,
    DRIVE_POSITION_UNIT_DEG,
    IPO_MODULE,
    PROG_SUFFIX,
    RAD_FACTOR,
    MotionInfo,
)

DEFAULT_ROBOT_TYPE = "#KR210R2700_2 C4 FLR"
IPO_STEP_S = 0.012
DRIVE_STEP_S = 0.004
FIXED_DATE = datetime(2026, 1, 1, 12, 0, 0)


def _grid(t: np.ndarray, step: float) -> np.ndarray:
    count = int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    return t[0] + step * np.arange(count)


def _resample(t: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(grid, t, values[:, j]) for j in range(values.shape[1])])


def _header(robot_type: str, date: datetime, channels: list[dict], time_channel: dict,
            newline: str) -> bytes:
    lines = ["DIAEXTENDED  {@:ENGLISH", "", "#BEGINGLOBALHEADER", "1,WINDOWS", "2,KUKA.Trace",
             "101,KUKA.Trace", f"102,{robot_type}", f"104,{date:%m-%d-%Y}", f"105,{date:%H:%M:%S}",
             "#ENDGLOBALHEADER"]
    for ch in [time_channel, *channels]:
        lines.append("#BEGINCHANNELHEADER")
        lines += [f"{key},{value}" for key, value in ch.items()]
        lines.append("#ENDCHANNELHEADER")
    return (newline.join(lines) + newline).encode("latin-1")


def _module(path_dat: Path, robot_type: str, date: datetime, step: float, start: float,
            named: list[tuple[str, str, str, np.ndarray, float]], newline: str,
            drop_keys: dict[str, Iterable[int]]) -> list[Path]:
    """One ``.dat`` + ``.r64``: ``named`` = (name, comment, unit, stored values, factor)."""
    r64 = path_dat.with_suffix(".r64")
    samples = len(named[0][3]) if named else 0
    time_channel = {200: "Zeit", 201: "Time", 202: "s", 210: "IMPLIZIT", 213: "BLOCK", 214: "REAL64",
                    220: samples, 240: repr(float(start)), 241: repr(float(step))}
    channels = []
    for column, (name, comment, unit, _, factor) in enumerate(named, start=1):
        keys = {200: name, 201: comment, 202: unit, 210: "EXPLIZIT", 211: r64.name, 213: "BLOCK",
                214: "REAL64", 220: samples, 221: column, 240: "0", 241: repr(float(factor))}
        for key in drop_keys.get(name, ()):
            keys.pop(key, None)
        channels.append(keys)
    table = np.column_stack([values for *_, values, _ in named]) if named else np.zeros((0, 0))
    write_atomic(path_dat, _header(robot_type, date, channels, time_channel, newline))
    write_atomic(r64, np.ascontiguousarray(table, dtype="<f8").tobytes())
    return [path_dat, r64]


def _axes_text(values: Sequence[float] | None) -> str | None:
    if values is None:
        return None
    return "{ " + ", ".join(f"a{i} {float(v):.6f}" for i, v in enumerate(values, start=1)) + " }"


def motion_info_text(events: Iterable[MotionInfo | dict], robot_type: str, newline: str = "\r\n",
                     header_extra: dict[str, str] | None = None) -> str:
    """The ``_PROG.TXT`` of ``events`` (MotionInfo or dicts of its fields)."""
    lines = ["#BEGINHEADER", f"ROBOT TYPE: {robot_type}"]
    lines += [f"{k}: {v}" for k, v in (header_extra or {}).items()]
    lines.append("#ENDHEADER")
    for event in events:
        e = event if isinstance(event, MotionInfo) else MotionInfo(**event)
        rows = [("TIME", f"{e.time_s:.6f}")]
        if e.end_time_s is not None:
            rows.append(("ENDTIME", f"{e.end_time_s:.6f}"))
        rows += [("MODULE", e.module), ("FUNCTION/PROCEDURE", e.function), ("TYPE", e.type),
                 ("SIGNAL", e.signal), ("LINE", None if e.line is None else str(e.line)),
                 ("POINT NAME", e.point_name), ("POINT COORDINATES", e.point_coordinates),
                 ("BLENDING", e.blending), ("VELOCITIES", _axes_text(e.velocities_pct)),
                 ("ACCELERATIONS", _axes_text(e.accelerations_pct)), ("BASE", e.base),
                 ("TOOL", e.tool), ("LOAD", e.load)]
        if e.override_pct is not None:
            rows.append(("OVERRIDE", f"{e.override_pct:.1f}"))
        rows += [(k, v) for k, v in e.fields.items() if k not in {r[0] for r in rows}]
        lines.append("#BEGINMOTIONINFO")
        lines += [f"  {k}: {v}" for k, v in rows if v is not None]
        lines.append("#ENDMOTIONINFO")
    return newline.join(lines) + newline


def write_trace(prefix: str | Path, t, q_deg, tau_nm=None, motion_info: Iterable = (),
                robot_type: str = DEFAULT_ROBOT_TYPE, *, gear_ratio=None, drives: Iterable[int] | None = None,
                ipo_step_s: float = IPO_STEP_S, drive_step_s: float = DRIVE_STEP_S, crlf: bool = True,
                date: datetime = FIXED_DATE, channel_order: Sequence[str] | None = None,
                extra_channels: dict[str, tuple[str, np.ndarray]] | None = None,
                drop_keys: dict[str, Iterable[int]] | None = None, prog: bool = True,
                prog_header: dict[str, str] | None = None, q_cmd_deg=None,
                ipo_command: bool = False) -> list[Path]:
    """Write ``<prefix>_KRCIpo.dat/.r64``, ``<prefix>_NextGenDrive#j.dat/.r64`` and ``_PROG.TXT``.

    ``t`` (N,) [s from the trace start], ``q_deg`` (N, 6), ``tau_nm`` (N, 6) or None, NaN
    columns meaning "no torque channel for this axis"; ``motion_info`` the PROG.TXT events.
    ``drives`` the axes that get a NextGenDrive module (default: all six; () none);
    ``gear_ratio`` (6,) motor -> output (default: the default robot description's).
    ``channel_order`` KRCIpo channel names in the order to write them (others after);
    ``extra_channels`` ``{name: (unit, values at t)}`` added to KRCIpo; ``drop_keys``
    ``{channel name: keys}`` left out (to write damaged headers for tests). ``q_cmd_deg`` (N, 6)
    the commanded angles (the drives' Sollposition; default ``q_deg``), also written to KRCIpo as
    ``AxisPos_CmdIpo1..6`` with ``ipo_command``. Returns the paths.
    """
    prefix = Path(prefix)
    t = np.asarray(t, dtype=float)
    q_deg = np.asarray(q_deg, dtype=float)
    newline = "\r\n" if crlf else "\n"
    drop_keys = drop_keys or {}
    drives = tuple(range(1, AXES + 1)) if drives is None else tuple(drives)
    written: list[Path] = []
    q_cmd = q_deg if q_cmd_deg is None else np.asarray(q_cmd_deg, dtype=float)
    ipo_grid = _grid(t, ipo_step_s)
    q_ipo = _resample(t, q_deg, ipo_grid)
    named = [(f"AxisPos_Act{j}", "Axis position actual", "°", q_ipo[:, j - 1] / RAD_FACTOR, RAD_FACTOR)
             for j in range(1, AXES + 1)]
    if ipo_command:
        cmd_ipo = _resample(t, q_cmd, ipo_grid)
        named += [(f"AxisPos_CmdIpo{j}", "Axis position command", "°", cmd_ipo[:, j - 1] / RAD_FACTOR,
                   RAD_FACTOR) for j in range(1, AXES + 1)]
    if tau_nm is not None:
        tau_nm = np.asarray(tau_nm, dtype=float)
        for j in range(1, AXES + 1):
            column = tau_nm[:, j - 1]
            if np.isfinite(column).all():
                values = np.interp(ipo_grid, t, column)
                named.append((f"GearTorq_Act{j}", "Gear torque actual", "Nm", values, 1.0))
    for name, (unit, values) in (extra_channels or {}).items():
        named.append((name, "extra", unit, np.interp(ipo_grid, t, np.asarray(values, float)), 1.0))
    if channel_order:
        rank = {name: k for k, name in enumerate(channel_order)}
        named.sort(key=lambda c: rank.get(c[0], len(rank)))
    written += _module(prefix.with_name(f"{prefix.name}_{IPO_MODULE}.dat"), robot_type, date, ipo_step_s,
                       float(t[0]), named, newline, drop_keys)
    if drives:
        if gear_ratio is None:
            from ..robot.description import load_robot

            gear_ratio = load_robot().gear_ratio
        ratio = np.asarray(gear_ratio, dtype=float)
        drive_grid = _grid(t, drive_step_s)
        q_drive = _resample(t, q_deg, drive_grid)
        q_drive_cmd = _resample(t, q_cmd, drive_grid)
        for j in drives:
            motor_udeg = (q_drive[:, j - 1] - q_drive[0, j - 1]) / ratio[j - 1] / DRIVE_POSITION_UNIT_DEG
            cmd_udeg = (q_drive_cmd[:, j - 1] - q_drive[0, j - 1]) / ratio[j - 1] / DRIVE_POSITION_UNIT_DEG
            speed = np.gradient(motor_udeg * DRIVE_POSITION_UNIT_DEG, drive_step_s)
            channels = [("Sollposition", "Position command", "1e-6 °", cmd_udeg, 1.0),
                        ("Istposition", "Position actual", "1e-6 °", motor_udeg, 1.0),
                        ("Istgeschwindigkeit", "Speed actual", "°/s", speed, 1.0)]
            written += _module(prefix.with_name(f"{prefix.name}_{DRIVE_MODULE}#{j}.dat"), robot_type, date,
                               drive_step_s, float(t[0]), channels, newline, drop_keys)
    if prog:
        path = prefix.with_name(prefix.name + PROG_SUFFIX)
        write_atomic(path, motion_info_text(motion_info, robot_type, newline, prog_header).encode("latin-1"))
        written.append(path)
    return written
