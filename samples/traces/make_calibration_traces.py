"""Make the SYNTHETIC calibration samples (run: python samples/traces/make_calibration_traces.py).

SYNTHETIC: nothing here was recorded on a robot. The "robot" is tools/synthetic_robot.py, a
simulator built unlike krlopt's controller model on purpose (its own S-curve, torque shares per
axis group with rotor inertia and caps, a quintic blend, a moving average followed by a
first-order lag, Stribeck friction, sensor noise with a fixed seed), so that calibrating krlopt
on its recordings shows the calibration's error. It writes:

- ``calibration/kalibrierung.csv`` and the KUKA.Trace recording ``calibration/kalibrierung_*``:
  the four-move program ``calibration/Kalibrierung.src`` as that robot runs it (4 ms);
- ``calibration/synthetic_robot.toml``: ``krlopt calibrate`` of that recording (an overlay of
  kr210-r2700-2);
- the thesis cell's pair for ``krlopt check``, in ``thesis_synthetic/``: ``before.csv`` /
  ``after.csv`` and the KUKA.Trace recordings ``before_*`` / ``after_*``: the move last process point ->
  HOME of samples/kleben_seitenwand as written, and as ``krlopt optimize --robot
  calibration/synthetic_robot.toml`` rewrites it (its via point), both run on that robot.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from tools.synthetic_robot import Move, SyntheticRobot, write_csv, write_kuka_trace  # noqa: E402

POSES = {
    "HOME": [-7.61, -119.27, 88.49, 10.27, 32.41, -10.19],
    "START": [-53.8, -70.34, 98.82, -69.87, -58.7, 55.7],
    "WRIST": [-30.0, -95.0, 110.0, 60.0, 50.0, -100.0],
    "P1": [-14.83, -105.81, 136.16, -27.67, -33.44, 22.89],
}
ROBOT_TYPE = "#KR210R2700-2 C4"  # the header of a recording of the base robot type (synthetic)


def _cli(*args) -> str:
    from click.testing import CliRunner

    from krlopt.cli import cli

    result = CliRunner().invoke(cli, [str(a) for a in args])
    if result.exit_code != 0:
        raise SystemExit(f"krlopt {' '.join(map(str, args))} failed:\n{result.output}")
    return result.output


def main(out: Path = HERE) -> None:
    robot = SyntheticRobot()
    p = {k: np.array(v) for k, v in POSES.items()}
    cal = out / "calibration"
    cal.mkdir(parents=True, exist_ok=True)
    program = [Move(p["START"]), Move(p["WRIST"]), Move(p["P1"], blend=("cdis", 1000.0)), Move(p["HOME"])]
    rec = robot.run(p["HOME"], program)
    write_csv(cal / "kalibrierung.csv", rec)
    write_kuka_trace(cal / "kalibrierung", rec, ROBOT_TYPE)
    overlay = cal / "synthetic_robot.toml"
    print(_cli("calibrate", cal / "kalibrierung.csv", "--program", cal / "Kalibrierung.src", "-o", overlay))
    text = overlay.read_text(encoding="utf-8")  # the sample names its recording relative to this folder
    overlay.write_text(text.replace(str(cal / "kalibrierung.csv"), "kalibrierung.csv").replace(
        str(cal / "Kalibrierung.src"), "Kalibrierung.src"), encoding="utf-8")
    from krlopt.measure.program import program_move

    with tempfile.TemporaryDirectory() as tmp:
        opt = Path(tmp) / "out"
        print(_cli("optimize", ROOT / "samples" / "kleben_seitenwand", "--robot", overlay, "-o", opt))
        src = opt / "KlebenSeitenwand.src"
        line = next(n for n, s in enumerate(src.read_text(encoding="latin-1").splitlines(), 1)
                    if s.strip().upper() == "PTP XHOME" and n > 70)
        w = program_move(src, line, str(overlay), opt)
        shutil.rmtree(opt)
    before = [Move(w.end, w.vel_percent, w.acc_percent)]
    after = [Move(w.via, w.via_vel_percent, w.via_acc_percent, blend=(w.via_approx.mode, w.via_approx.value)),
             Move(w.end, w.vel_percent, w.acc_percent)]
    pair = out / "thesis_synthetic"
    pair.mkdir(exist_ok=True)
    for name, moves in (("before", before), ("after", after)):
        rec = robot.run(w.start, moves)
        write_csv(pair / f"{name}.csv", rec)
        write_kuka_trace(pair / name, rec, ROBOT_TYPE)
    t0, e0 = robot.program(w.start, before)
    t1, e1 = robot.program(w.start, after)
    print(f"on the synthetic robot: original {t0:.3f} s {e0:.1f} J, via program {t1:.3f} s {e1:.1f} J "
          f"({100 * (e0 - e1) / e0:.1f} % at {t1 - t0:+.3f} s); via {np.round(w.via, 4).tolist()}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
