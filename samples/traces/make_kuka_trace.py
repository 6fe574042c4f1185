"""Make the synthetic KUKA.Trace pair of the thesis cell (run: python samples/traces/make_kuka_trace.py).

SYNTHETIC: nothing here was recorded on a robot. A stand-in controller, not krlopt's controller
model, runs the end of program KlebenSeitenwand (samples/kleben_seitenwand) twice:

- ``kuka/thesis_before``: at rest on the last process point, then ``PTP XHOME`` (line 78);
- ``kuka/thesis_after``: the same with the via point ``krlopt optimize`` writes (run here into a
  temporary folder; the via and its line are read back from that output), blended into the move.

The stand-in: every PTP motion is a phase-synchronous trapezoid (each axis' speed limit x VEL,
a fixed acceleration per axis, the leading axis sets the time), smoothed by a 100 ms moving
average (a setpoint filter); a via blends by superposition from the middle of its motion.
Gear torques: rigid-body dynamics with friction of the default robot description on that
motion, with noise. The drive starts 50 ms after the motion event's TIME; ENDTIME - TIME is
the trapezoid's time. Written with krlopt.measure.trace_writer in the KUKA.Trace format of
domain.md section 10 (KRCIpo 12 ms, NextGenDrive#1..6 4 ms, PROG.TXT).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from krlopt.krl.parse import parse_program
from krlopt.measure.trace import MotionInfo
from krlopt.measure.trace_writer import write_trace
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics

HERE = Path(__file__).resolve().parent
CELL = HERE.parent / "kleben_seitenwand"
STEP = 0.001  # the stand-in's own step; the writer samples 12 ms and 4 ms from it
ACC_DEG_S2 = np.array([180.0, 150.0, 200.0, 250.0, 250.0, 300.0])  # the stand-in's accelerations
FILTER_S = 0.1
DRIVE_DELAY_S = 0.05
SEED = 2026
LAST_POINT = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])  # XP6, as the flow analysis has it
HOME = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
MODULE = "KLEBENSEITENWAND"
ROBOT_TYPE = "#KR210R2700_2 C4 FLR"


def trapezoid(start, end, vel_pct=100.0):
    """(time [s], function u -> travel share) of a synchronous PTP from ``start`` to ``end``."""
    v = load_robot().speed_deg_s * vel_pct / 100.0
    d = np.abs(np.asarray(end) - np.asarray(start))
    times = np.where(d > v**2 / ACC_DEG_S2, d / v + v / ACC_DEG_S2, 2 * np.sqrt(d / ACC_DEG_S2))
    lead = int(np.argmax(times))
    total = float(times[lead])
    ramp = min(v[lead] / ACC_DEG_S2[lead], total / 2) / total  # share of the time accelerating

    def share(u):
        u = np.clip(u, 0.0, 1.0)
        peak = 1.0 / (1.0 - ramp)  # normalised cruise speed
        up = 0.5 * peak / ramp * u**2
        mid = 0.5 * peak * ramp + peak * (u - ramp)
        down = 1.0 - 0.5 * peak / ramp * (1.0 - u) ** 2
        return np.where(u < ramp, up, np.where(u > 1.0 - ramp, down, mid))

    return total, share


def run(motions, lead_s=0.5, tail_s=0.6):
    """Positions of motions [(target, line, point, blend_from_middle)] from LAST_POINT."""
    here, clock = LAST_POINT.copy(), lead_s
    parts, events = [], []
    for target, line, point, blended in motions:
        total, share = trapezoid(here, target)
        parts.append((clock, total, share, here.copy(), np.asarray(target, float)))
        events.append(MotionInfo(round(clock - DRIVE_DELAY_S, 3), "START", "PTP", MODULE, MODULE, line, point,
                                 end_time_s=round(clock - DRIVE_DELAY_S + total, 3),
                                 blending="C_DIS" if blended else "NONE", velocities_pct=(100.0,) * 6,
                                 accelerations_pct=(100.0,) * 6, base="{ x 0.0, y 0.0, z 0.0 }",
                                 tool="{ x 0.0, y 0.0, z 0.0 }", load="{ M 0.0 }"))
        clock += total / 2 if blended else total
        here = np.asarray(target, float)
    t = np.arange(0.0, clock + tail_s + FILTER_S, STEP)
    q = np.tile(LAST_POINT, (len(t), 1))
    for begin, total, share, a, b in parts:
        q = q + (b - a) * share((t - begin) / total)[:, None]
    width = int(round(FILTER_S / STEP)) | 1
    padded = np.vstack([np.repeat(q[:1], width, 0), q, np.repeat(q[-1:], width, 0)])
    kernel = np.ones(width) / width
    q = np.column_stack([np.convolve(padded[:, j], kernel, "same") for j in range(6)])[width:-width]
    ends = [MotionInfo(round(b + tot + FILTER_S / 2, 3), "END", "PTP", MODULE, MODULE, e.line, e.point_name)
            for (b, tot, *_), e in zip(parts, events, strict=True)]
    return t, q, sorted(events + ends, key=lambda e: e.time_s)


def torques(t, q, seed):
    dyn = build_dynamics()
    qr = np.radians(q)
    qd = np.gradient(qr, STEP, axis=0)
    qdd = np.gradient(qd, STEP, axis=0)
    tau = dyn.torques(qr, qd, qdd)
    rng = np.random.default_rng(seed)
    return tau + rng.normal(0.0, 1.0, tau.shape) * (2.0 + 0.01 * np.abs(tau))


def optimized_via():
    """The via point and the lines ``optimize --nominal`` writes for the thesis cell (into a temp
    folder): the single-model via that rides the wrist's speed limit, which this stand-in robot
    makes cost takt (check: revert)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        subprocess.run([sys.executable, "-m", "krlopt", "optimize", str(CELL), "-o", str(out),
                        "--no-progress", "--jobs", "1", "--nominal"], check=True, capture_output=True)
        program = parse_program(out / "KlebenSeitenwand.src")
    via = next(m for m in program.motions if (m.target or "").upper().startswith("XVIAJUSTOPTUP"))
    move = program.motions[program.motions.index(via) + 1]
    decl = program.dat.find(via.target)
    values = np.array([float(decl.value.fields[f"A{i}"]) for i in range(1, 7)])
    return values, via.line, move.line, via.target[1:]


def main(outdir: Path = HERE / "kuka") -> None:
    outdir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    t, q, events = run([(HOME, 78, "HOME", False)])
    write_trace(outdir / "thesis_before", t, q + rng.normal(0, 5e-4, q.shape), torques(t, q, SEED), events,
                ROBOT_TYPE)
    via, via_line, move_line, via_name = optimized_via()
    t, q, events = run([(via, via_line, via_name, True), (HOME, move_line, "HOME", False)])
    write_trace(outdir / "thesis_after", t, q + rng.normal(0, 5e-4, q.shape), torques(t, q, SEED + 1), events,
                ROBOT_TYPE)
    print(f"wrote {outdir}/thesis_before_* and thesis_after_* (via {via_name} at line {via_line}, "
          f"the move at line {move_line})")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "kuka")
