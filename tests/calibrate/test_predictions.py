"""#22 done-when: a description calibrated on ONE recording of a four-move program of a robot
krlopt does not know (tools/synthetic_robot.py, CSV at 4 ms) predicts unseen via programs on
those poses on that robot (duration to standstill within max(0.03 s, 2 %), energy within 5 %),
and optimised with it the thesis cell's via point saves >= 8 % at <= +0.03 s on that robot.

The robot is another controller (its own S-curve, grouped torque shares with rotor inertia and
caps, a quintic blend, a moving average followed by a first-order lag, Stribeck friction, noise):
the figures are the calibration's error, not a round trip.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import SAMPLES

from .conftest import POSES

# the unseen programs: start -> via (PTP ... C_DIS, APO_DIST 500, as krlopt writes its via) -> end;
# vias about the middle, the arm's axes +-15 deg and the wrist's +-5 deg off it (seed 7)
PAIRS = [("START", "HOME"), ("HOME", "START"), ("P1", "HOME"), ("P1", "START"),
         ("START", "WRIST"), ("WRIST", "HOME"), ("P1", "WRIST"), ("WRIST", "START")]


def via_programs():
    rng = np.random.default_rng(7)
    out = []
    for a, b in PAIRS:
        via = 0.5 * (POSES[a] + POSES[b]) + rng.uniform(-1, 1, 6) * np.array([15, 15, 15, 5, 5, 5])
        out.append((a, b, via))
    return out


def predicted(overlay, start, via, end):
    from krlopt.motion.base import Approximation, PtpSegment
    from krlopt.motion.controller import ControllerMotion
    from krlopt.motion.simulate import simulate_motion
    from krlopt.robot.description import load_robot
    from krlopt.robot.dynamics import build_dynamics

    desc = load_robot(overlay)
    segments = [PtpSegment(via, approx=Approximation("cdis", 500.0)), PtpSegment(end)]
    sim = simulate_motion(build_dynamics(desc), ControllerMotion.from_description(desc), start, segments)
    return sim.duration_s, sim.energies["dc-bus"]


def assert_every_program_holds(rows):
    """The done-when on :func:`errors`' rows: each duration within its allowance, energy within 5 %."""
    bad = [r for r in rows if abs(r[1]) > r[2] or abs(r[3]) > 0.05]
    assert not bad, "\n".join(f"{n}: dt {dt:+.3f} s (allowed {a:.3f}), dE {100 * de:+.1f} %"
                              for n, dt, a, de in rows)


def errors(robot, overlay, programs):
    from tools.synthetic_robot import Move

    rows = []
    for a, b, via in programs:
        t_robot, e_robot = robot.program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
        t_model, e_model = predicted(overlay, POSES[a], via, POSES[b])
        allowed = max(0.03, 0.02 * t_robot)
        rows.append((f"{a}->{b}", t_model - t_robot, allowed, (e_model - e_robot) / e_robot))
    return rows


def test_the_recorded_runs_are_met_and_the_constants_found_where_the_recording_shows_them(quick_overlay):
    _, doc = quick_overlay
    for run in doc["residuals"]:  # duration departure -> standstill
        assert abs(run["duration_model_s"] - run["duration_measured_s"]) < 0.02, run
    by_name = {c["name"]: c for c in doc["constants"]}
    # the robot's wrist caps 330 / 300 deg/s^2 (A4 / A5 lead a recorded move; A6 never does)
    assert by_name["acceleration_cap_deg_s2[A4]"]["value"] == pytest.approx(330.0, rel=0.05)
    assert by_name["acceleration_cap_deg_s2[A5]"]["value"] == pytest.approx(300.0, rel=0.05)
    assert by_name["acceleration_cap_deg_s2[A6]"]["sigma"] is None  # not seen: a lower bound
    assert by_name["acceleration_cap_deg_s2[A6]"]["value"] <= 520.0
    # friction: the robot's Coulomb + its Stribeck excess lies above the fitted Coulomb
    coulomb = np.array([150.0, 190.0, 120.0, 32.0, 24.0, 13.0])
    fitted = np.array([by_name[f"coulomb_nm[A{i}]"]["value"] for i in range(1, 7)])
    assert np.all(np.abs(fitted / coulomb - 1) < 0.15), fitted
    assert doc["friction"] is not None
    # the structure: the robot blends by a quintic and filters by a moving average of 120 ms and a
    # first-order lag of 30 ms; the fit finds both forms and both lengths
    assert doc["motion"]["blend"] == "quintic"
    assert doc["motion"]["setpoint_filter"] == "moving_average_lag"
    assert doc["motion"]["setpoint_filter_s"] == pytest.approx(0.120, rel=0.1)
    assert doc["motion"]["setpoint_filter_lag_s"] == pytest.approx(0.030, rel=0.15)
    assert doc["motion"]["blend_within_speed_limits"] is True  # the physical rule, fitted and written


# the programs whose forecast depends on no constant the recording leaves open: the arm-led ones
# between the thesis poses depend on the main axes' torque share (bounded from below only), and
# WRIST -> HOME on the A6 cap (never reached in the recording)
IDENTIFIED = [("P1", "HOME"), ("START", "WRIST"), ("P1", "WRIST"), ("WRIST", "START")]


def test_quick_the_unseen_via_programs_that_the_recording_determines_hold_on_the_robot(robot, quick_overlay):
    """The via programs whose forecast rests on constants the recording shows (the wrist caps it
    reaches, the filter, the quintic blend and its earliest start, the friction) hold with the
    description as written: within 0.01 s and 1 % (the done-when allows max(0.03 s, 2 %), 5 %)."""
    overlay, _ = quick_overlay
    programs = [p for p in via_programs() if p[:2] in IDENTIFIED]
    assert len(programs) == 4
    for name, dt, _, de in errors(robot, overlay, programs):
        assert abs(dt) <= 0.01, (name, dt)
        assert abs(de) <= 0.01, (name, de)


def with_the_robots_open_constants(robot, overlay, tmp_path):
    """The overlay with the two constants the recording cannot identify set to the robot's own:
    the main axes' torque share (0.56, inside the reported 'at least ...') and the A6 cap (520,
    above the reported lower bound)."""
    import re

    text = overlay.read_text(encoding="utf-8")
    text = re.sub(r"^acc_torque_share = .*$", f"acc_torque_share = {robot.c.share_main}", text, flags=re.M)
    text = re.sub(r"^(acceleration_cap_deg_s2 = \[.*), [0-9.]+\]$", rf"\1, {robot.c.cap_deg_s2[5]}]", text,
                  flags=re.M)
    out = tmp_path / "robot_open_constants.toml"
    out.write_text(text, encoding="utf-8")
    return out


@pytest.mark.slow
def test_eight_unseen_via_programs_hold_on_the_robot(robot, full_overlay):
    """The done-when on the description as written. The two constants the recording bounds from
    below only are written as the medians of the base's priors above their bounds: the main axes'
    share (at least 0.522, the robot's 0.56) and the A6 cap (at least 442, the robot's 520). Written
    at the bound (the share) and at the estimate (A6, 484) they gave 4 of 8 (stop 23's strict
    xfail): START->HOME +0.035 s, HOME->START -9.6 %, P1->START +0.030 s, WRIST->HOME +0.031 s."""
    overlay, _ = full_overlay
    rows = errors(robot, overlay, via_programs())
    assert_every_program_holds(rows)


def predictions_over_the_variants(overlay, start, via, end):
    """(duration, energy) per member of the overlay's controller variant set, default first."""
    from krlopt.motion.base import Approximation, PtpSegment
    from krlopt.motion.controller import ControllerMotion
    from krlopt.motion.simulate import simulate_motion
    from krlopt.motion.variants import motion_variants
    from krlopt.robot.description import load_robot
    from krlopt.robot.dynamics import build_dynamics

    out = {}
    for v in motion_variants(load_robot(overlay)):
        segments = [PtpSegment(via, approx=Approximation("cdis", 500.0)), PtpSegment(end)]
        motion = ControllerMotion.from_description(v.desc)
        sim = simulate_motion(build_dynamics(v.desc), motion, start, segments)
        out[v.name] = (sim.duration_s, sim.energies["dc-bus"])
    return out


def test_the_variant_set_krlopt_acts_on_spans_the_robot_on_all_eight(robot, quick_overlay):
    """What krlopt acts on where the recording leaves a constant open: the robust optimisation
    over the overlay's variant set, the calibrated model plus the ends of what the recording leaves
    open (open_acc_torque_share: 1.0; bound_cap_A6: the A6 cap's bound, below the estimate written;
    open_cap_A6: no cap). On each of the eight programs the
    robot's duration and energy lie within that set's range, widened by the done-when's tolerance."""
    from tools.synthetic_robot import Move

    overlay, doc = quick_overlay
    kept = {v["name"] for v in doc["variants"] if v["verdict"] == "kept"}
    assert kept == {"bound_acc_torque_share", "open_acc_torque_share", "bound_cap_A6", "open_cap_A6"}
    for a, b, via in via_programs():
        t_robot, e_robot = robot.program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
        runs = predictions_over_the_variants(overlay, POSES[a], via, POSES[b])
        assert list(runs)[0] == "default" and len(runs) == 5
        times, energies = zip(*runs.values(), strict=True)
        allowed = max(0.03, 0.02 * t_robot)
        assert min(times) - allowed <= t_robot <= max(times) + allowed, (a, b, runs, t_robot)
        assert 0.95 * min(energies) <= e_robot <= 1.05 * max(energies), (a, b, runs, e_robot)


def test_the_misses_are_the_constants_the_recording_cannot_identify(robot, quick_overlay, tmp_path):
    """With the torque share and the A6 cap at the robot's values (both inside what calibrate
    reports of them), all eight unseen via programs hold, within 0.01 s and 1 %: the model's
    structure and every constant the recording shows are right; what misses is what the
    recording cannot show (record a move the main axes lead and one A6 leads)."""
    overlay = with_the_robots_open_constants(robot, quick_overlay[0], tmp_path)
    for name, dt, _, de in errors(robot, overlay, via_programs()):
        assert abs(dt) <= 0.01, (name, dt)
        assert abs(de) <= 0.01, (name, de)
    by_name = {c["name"]: c for c in quick_overlay[1]["constants"]}
    assert by_name["acceleration_cap_deg_s2[A6]"]["value"] <= robot.c.cap_deg_s2[5]  # a lower bound
    share = by_name["acc_torque_share"]
    assert share["sigma"] is None and share["note"].startswith("at least")


def thesis_cell_on_robot(robot, overlay, tmp_path):
    """optimize the thesis cell with the overlay, then run the written program on the robot:
    (saving, time change) of the via program against the original."""
    from click.testing import CliRunner

    from krlopt.cli import cli
    from krlopt.measure.program import program_move
    from tools.synthetic_robot import Move

    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["optimize", str(SAMPLES / "kleben_seitenwand"), "--robot", str(overlay),
                                      "-o", str(out)])
    assert result.exit_code == 0, result.output
    src = out / "KlebenSeitenwand.src"
    line = next(n for n, text in enumerate(src.read_text(encoding="latin-1").splitlines(), 1)
                if text.strip().upper() == "PTP XHOME" and n > 70)
    w = program_move(src, line, str(overlay), out)
    assert w.via is not None
    t0, e0 = robot.program(w.start, [Move(w.end, w.vel_percent, w.acc_percent)])
    blend = (w.via_approx.mode, w.via_approx.value)
    t1, e1 = robot.program(w.start, [Move(w.via, w.via_vel_percent, w.via_acc_percent, blend=blend),
                                     Move(w.end, w.vel_percent, w.acc_percent)])
    return (e0 - e1) / e0, t1 - t0


def test_the_thesis_cell_optimised_with_the_calibration_saves_on_the_robot(robot, quick_overlay, tmp_path):
    saving, dt = thesis_cell_on_robot(robot, quick_overlay[0], tmp_path)
    assert saving >= 0.08 and dt <= 0.03, (saving, dt)


def test_the_main_axes_share_is_reported_as_the_one_sided_bound_it_is(robot, quick_overlay):
    """No recorded run is limited by A1-A3, but HOME->START nearly is: the recording bounds the share
    from below only (sigma inf) and says so with the bound. Written: the median of the base's prior
    (log-normal about its 0.4246, [calibration_prior] sigma 0.2 in log) above the bound, not the
    bound (stop 23 wrote the bound 0.522: START->HOME +0.035 s, HOME->START -9.6 %, misses); the
    variants bound_acc_torque_share and open_acc_torque_share run both ends. The ends matter: they
    forecast the arm-led START->HOME on either side of the robot, each off by more than the
    done-when's tolerance (docs/calibration.md), while the value written holds."""
    import re

    from scipy.stats import lognorm

    from tools.synthetic_robot import Move

    overlay, doc = quick_overlay
    share = next(c for c in doc["constants"] if c["name"] == "acc_torque_share")
    assert share["sigma"] is None or share["sigma"] == float("inf")  # JSON has no inf
    bound = float(re.match(r"at least (\d\.\d+):", share["note"]).group(1))
    assert 0.45 < bound < robot.c.share_main
    prior = lognorm(s=0.2, scale=0.4246)  # the median above the bound: half the mass above it lies above
    assert prior.sf(share["value"]) == pytest.approx(0.5 * prior.sf(bound), rel=0.02)
    a, b, via = next(p for p in via_programs() if p[:2] == ("START", "HOME"))
    t_robot, _ = robot.program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
    runs = predictions_over_the_variants(overlay, POSES[a], via, POSES[b])
    assert runs["bound_acc_torque_share"][0] - t_robot > 0.03  # the slow end
    assert runs["open_acc_torque_share"][0] - t_robot < -0.03  # the fast end
    assert abs(runs["default"][0] - t_robot) < 0.03  # what is written
