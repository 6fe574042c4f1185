"""Did a recorded run go through this program's via point? (``check``, #22 item 3)

A recording is matched to a move by the line of its motion info or by the poses of its ends,
neither of which tells one via point from another of the same name and line. Its axis positions
do, by two public facts about PTP (domain.md section 8):

* a synchronous PTP motion is a straight line in joint space, from its start to its target;
* blending never starts before the middle of the motion (at most half the programmed
  distance), nor, with C_DIS, before the TCP is within ``$APO.CDIS`` mm of the target, nor,
  with C_PTP, before the leading axis is within ``$APO.CPTP`` % of ``$APO_DIS_PTP``.

So until the blend begins, the robot is on the line from the move's start to the via point, and
it reaches at least the point of that line where the blend may begin at the earliest
(:func:`earliest_blend_fraction`; an exact stop: the via itself). A run of another via point
(the same name, optimised again) leaves that line in another direction and misses that point.

The tolerance is the recording's resolution at the closest sample: the axes' largest travel in
one sample period next to it (the point may lie between two samples, and the axes are
synchronous only to within a sample, domain.md section 10 rule 2), plus its noise floor (the
standstill tolerance its moves are timed by), plus the setpoint filter's rounding of the corner
where the blend begins, as the controller model forecasts it for this move (the forecast's own
closest approach to that point: about 0.03-0.12 deg on the thesis move over the variants).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

NEVER_BEFORE_FRACTION = 0.5  # domain.md §8: blending never starts before the middle of the motion
_LINE_SAMPLES = 2001  # where on the line the C_DIS distance is evaluated


@dataclass
class ViaPoseCheck:
    """How close a recorded run came to the point where the via's blend may begin at the earliest
    (``point_deg``, at ``fraction`` of the way from the move's start to the via; 1: exact stop,
    the via itself), against ``tolerance_deg``; and, for the report, its closest approach to the
    via itself against what the blend allows there."""

    via_point: str
    fraction: float
    point_deg: list[float]
    passes_deg: float
    tolerance_deg: float
    via_distance_deg: float
    via_allowance_deg: float
    blend: str

    @property
    def ok(self) -> bool:
        return self.passes_deg <= self.tolerance_deg and self.via_distance_deg <= self.via_allowance_deg

    def to_dict(self) -> dict:
        return {**asdict(self), "ok": self.ok}

    def reason(self) -> str:
        where = (f"OUT's {self.via_point} (an exact stop: the via itself)" if self.fraction >= 1.0 else
                 f"the point where the blend ({self.blend}) of OUT's {self.via_point} may begin at the "
                 f"earliest ({100 * self.fraction:.0f} % of the way along the PTP's straight line from the "
                 "move's start to the via)")
        return (f"the recording's via is not this program's via: re-record (the recorded path passes "
                f"{self.passes_deg:.2f} deg from {where} and {self.via_distance_deg:.2f} deg from the via; "
                f"the recording resolves {self.tolerance_deg:.2f} deg there, the blend allows "
                f"{self.via_allowance_deg:.2f} deg from the via)")


def blend_label(approx) -> str:
    from ..motion.timing import blend_text

    return "exact stop" if approx is None or not approx.blends else blend_text(approx)


def earliest_blend_fraction(desc, start_deg, via_deg, approx, tool=None, tool_known: bool = True) -> float:
    """How far along the straight line start -> via (0..1) the blend may begin at the earliest:
    1 for an exact stop; else the later of the middle and, where the program's figure places it
    on the line, the C_DIS / C_PTP threshold (C_VEL depends on the speed, not the pose: the middle
    alone). A C_DIS threshold needs the TCP: with the tool not known, the middle alone."""
    if approx is None or not approx.blends:
        return 1.0
    start, via = np.asarray(start_deg, float), np.asarray(via_deg, float)
    delta = via - start
    fraction = NEVER_BEFORE_FRACTION
    if approx.mode == "cptp":
        from ..motion.controller import motion_parameters

        par = motion_parameters(desc)
        lead = int(np.argmax(np.abs(delta) / par.speed_deg_s))
        travel = abs(float(delta[lead]))
        if travel > 0:
            fraction = max(fraction, 1.0 - approx.value / 100.0 * float(par.apo_dis_ptp_deg[lead]) / travel)
    elif approx.mode == "cdis" and tool_known:
        from ..robot.kinematics import tcp_positions

        s = np.linspace(0.0, 1.0, _LINE_SAMPLES)
        pos = tcp_positions(desc, start + s[:, None] * delta, tool=tool)
        within = np.flatnonzero(np.linalg.norm(pos - pos[-1], axis=1) < approx.value)
        if within.size:
            fraction = max(fraction, float(s[within[0]]))
    return min(fraction, 1.0)


def _closest(q: np.ndarray, point: np.ndarray) -> tuple[float, int]:
    distance = np.abs(q - point).max(axis=1)
    k = int(distance.argmin())
    return float(distance[k]), k


def _resolution(q: np.ndarray, k: int, noise_deg: float) -> float:
    """The axes' largest travel in one sample period next to sample ``k``, plus ``noise_deg``."""
    lo, hi = max(k - 1, 0), min(k + 1, len(q) - 1)
    step = float(np.abs(np.diff(q[lo:hi + 1], axis=0)).max()) if hi > lo else 0.0
    return step + noise_deg


def via_pose_check(recorded_deg, start_deg, via_deg, approx, desc, *, via_point: str = "",
                   forecast_deg=None, noise_deg: float = 0.0, tool=None,
                   tool_known: bool = True) -> ViaPoseCheck:
    """Check a recorded run (``recorded_deg``: its axis positions, (N, 6), from the move's start
    to its end) against the via point at ``via_deg`` that OUT's program holds (module docstring)."""
    q = np.asarray(recorded_deg, float)
    start, via = np.asarray(start_deg, float), np.asarray(via_deg, float)
    fraction = earliest_blend_fraction(desc, start, via, approx, tool, tool_known)
    point = start + fraction * (via - start)
    passes, k = _closest(q, point)
    corner = 0.0 if forecast_deg is None or fraction >= 1.0 else _closest(np.asarray(forecast_deg, float),
                                                                           point)[0]
    tolerance = _resolution(q, k, noise_deg) + corner
    via_distance, _ = _closest(q, via)
    allowance = (1.0 - fraction) * float(np.abs(via - start).max()) + tolerance
    return ViaPoseCheck(via_point, fraction, [float(v) for v in point], passes, tolerance, via_distance,
                        allowance, blend_label(approx))
