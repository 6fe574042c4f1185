"""A recording read for calibration, and where in it each run of the program moved.

CSV and RSI logs are read by :func:`krlopt.measure.read.read_trace`; KUKA.Trace recordings
(``.dat``/``.r64``/``.trc``/``_PROG.TXT`` or their prefix) by engineer trace's
:func:`krlopt.measure.trace.read_trace` (interface I3) when it is installed. Speeds and
accelerations come from :func:`krlopt.measure.signal.process` (zero-phase Butterworth).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import KrlDataError, RobotError

DEPART_DEG = 0.05  # a run starts where some axis is this far from its start pose
ARRIVE_DEG = 0.01  # and stands still where every axis is this close to its end (standstill_tolerance_deg)
MARGIN_S = 0.15  # rest fitted before the departure and after the arrival


@dataclass
class Recorded:
    """Uniform samples of one recording: t (N,) [s], q_deg, qd_deg (N, 6), tau_nm (N, 6) (NaN
    where an axis has no torque), the robot type of its header (None for CSV/RSI)."""

    path: str
    t: np.ndarray
    q_deg: np.ndarray
    qd_deg: np.ndarray
    qdd_deg: np.ndarray
    tau_nm: np.ndarray
    robot_type: str | None = None

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


@dataclass(frozen=True)
class Window:
    """Where one run moved in a recording: sample indices of the fitted window, departure and arrival."""

    first: int
    last: int
    depart: int
    arrive: int


def _is_kuka_trace(path: Path) -> bool:
    if path.suffix.lower() in (".r64", ".trc") or path.name.upper().endswith("_PROG.TXT"):
        return True
    if path.suffix.lower() == ".dat" and path.is_file():
        with path.open("rb") as fh:
            return fh.read(16).lstrip().upper().startswith(b"DIAEXTENDED")
    return not path.exists() and bool(list(path.parent.glob(path.name + "_*")))


def read_recording(path, desc=None) -> Recorded:
    """Read one recording (CSV, RSI log or KUKA.Trace; its drives' gear ratios from ``desc``)."""
    from ..measure.read import Trace, read_trace
    from ..measure.signal import process

    path = Path(path)
    robot_type = None
    if _is_kuka_trace(path):
        from ..measure.trace import read_trace as read_kuka

        rec = read_kuka(path, robot=desc)
        tau = np.asarray(rec.tau_nm, float)
        trace = Trace(str(path), np.asarray(rec.t, float), np.asarray(rec.q_deg, float),
                      np.nan_to_num(tau), np.arange(1, len(rec.t) + 1))
        robot_type = rec.robot_type
    else:
        trace = read_trace(path)
        tau = trace.tau_nm
    sig = process(trace)
    if len(sig.time_s) != len(tau):  # gaps filled: torques on the signals' grid
        tau = sig.tau if np.all(np.isfinite(tau)) else np.full_like(sig.tau, np.nan)
    return Recorded(str(path), sig.time_s, np.degrees(sig.q_rad), np.degrees(sig.qd), np.degrees(sig.qdd),
                    np.asarray(tau, float), robot_type)


def _words(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


def check_robot_type(rec: Recorded, desc) -> None:
    """A recording's header naming another robot than ``desc`` is an error (calibrate fits ONE robot)."""
    if not rec.robot_type:
        return
    kind = _words(rec.robot_type.split()[0] if rec.robot_type.split() else rec.robot_type)
    names = [_words(desc.name), _words(desc.title)]
    base = desc.raw.get("overlay", {}).get("base")
    if base:
        names.append(_words(Path(str(base)).stem))
    if not any(kind and (kind in n or n in kind) for n in names if n):
        raise RobotError(f"{rec.path}: recorded on {rec.robot_type.strip()!r}, but --robot is {desc.name} "
                         f"({desc.title}); calibrate a recording with the description of its own robot")


def find_windows(rec: Recorded, runs) -> list[Window | None]:
    """Per run of the program (in order), where it moved in ``rec``; None for a run that does not
    move (its start is its end). The first run's start is the recording's first pose."""
    q = rec.q_deg
    n = len(q)
    margin = int(round(MARGIN_S / rec.dt))
    out, i = [], 0
    for k, run in enumerate(runs):
        start = q[0] if run.start is None else np.asarray(run.start, float)
        end = run.segments[-1].target_deg
        moving = max(np.abs(s.target_deg - (start if j == 0 else run.segments[j - 1].target_deg)).max()
                     for j, s in enumerate(run.segments))
        if moving < 2 * DEPART_DEG:
            out.append(None)
            continue
        away = np.flatnonzero(np.abs(q[i:] - start).max(axis=1) > DEPART_DEG)
        if away.size == 0:
            raise KrlDataError(f"run {k + 1} ({run.label}) never leaves its start pose in the recording",
                               rec.path)
        depart = i + int(away[0])
        dev = np.abs(q[depart:] - end).max(axis=1)
        reached = np.flatnonzero(dev < ARRIVE_DEG)
        if reached.size == 0:
            raise KrlDataError(f"run {k + 1} ({run.label}) never reaches its target "
                               f"{np.round(end, 2).tolist()} in the recording", rec.path)
        arrive = depart + int(reached[0])  # the approach is monotone: the first sample this close
        leaves = np.flatnonzero(dev[arrive - depart:] > ARRIVE_DEG)
        stop = arrive + (int(leaves[0]) if leaves.size else n - arrive)  # the next run leaves here
        out.append(Window(max(depart - margin, 0), min(arrive + margin, stop - 1, n - 1), depart, arrive))
        i = arrive
    return out
