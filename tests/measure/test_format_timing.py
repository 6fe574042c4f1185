"""One motion pair recorded as CSV and as KUKA.Trace (4 ms drives; 12 ms KRCIpo alone) measures the
same: every format is timed by one definition (krlopt/measure/axis_segment.py), from the onset to
standstill, the quantity the forecast predicts.

The recordings are made by the synthetic robot of tools/synthetic_robot.py (its own S-curve, a
moving average followed by a lag, noise; not krlopt's model), running the thesis move as
KlebenSeitenwand has it and as optimize rewrites it. The truth is the simulator's own: the
setpoint's start to standstill, every axis within 0.01 deg of the target, on its 1 ms grid
(``Recording.moves``). Before this definition the CSV pair measured +0.044 s (power-timed) and
the KUKA.Trace pair +0.021 s, for a true +0.022 s.
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.measure.check import check
from krlopt.measure.load import load_measurement
from krlopt.measure.program import program_move
from krlopt.measure.trace_writer import write_trace
from tests.conftest import SAMPLES

pytest.importorskip("pinocchio")
from tools.synthetic_robot import STEP, Move, SyntheticRobot, write_csv  # noqa: E402

ORIG = SAMPLES / "kleben_seitenwand"
TRUTH_GRID_S = 0.001  # the simulator's standstill is found on its 1 ms grid


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """OUT (optimize's via point for the thesis move), the recordings of both programs in each
    format, and the simulator's true (start, standstill) of each."""
    tmp = tmp_path_factory.mktemp("formats")
    out = tmp / "out"
    done = CliRunner().invoke(cli, ["optimize", str(ORIG), "-o", str(out), "--nominal", "--no-progress",
                                    "--jobs", "1"])
    assert done.exit_code == 0, done.output
    src = out / "KlebenSeitenwand.src"
    line = next(n for n, s in enumerate(src.read_text(encoding="latin-1").splitlines(), 1)
                if s.strip().upper() == "PTP XHOME" and n > 70)
    w = program_move(src, line, None, out)
    assert w.via is not None
    programs = {"before": [Move(w.end, w.vel_percent, w.acc_percent)],
                "after": [Move(w.via, w.via_vel_percent, w.via_acc_percent,
                               blend=(w.via_approx.mode, w.via_approx.value)),
                          Move(w.end, w.vel_percent, w.acc_percent)]}
    robot = SyntheticRobot()
    truth, files = {}, {}
    for name, moves in programs.items():
        rec = robot.run(w.start, moves)
        (truth[name],) = rec.moves
        truth[name + "_clean"] = (rec.t, rec.clean_q_deg, np.asarray(moves[-1].target_deg, float))
        write_csv(tmp / f"{name}.csv", rec)
        write_trace(tmp / name, rec.t, rec.q_deg, tau_nm=rec.tau_nm)
        write_trace(tmp / f"{name}_ipo", rec.t, rec.q_deg, tau_nm=rec.tau_nm, drives=())
        files[name] = {"csv": tmp / f"{name}.csv", "kuka-trace": tmp / name,
                       "krcipo-12ms": tmp / f"{name}_ipo"}
    return out, truth, files


FORMATS = {"csv": STEP, "kuka-trace": STEP, "krcipo-12ms": 0.012}  # each format's sample period [s]


def _true_change(truth) -> float:
    (a0, b0), (a1, b1) = truth["before"], truth["after"]
    return (b1 - a1) - (b0 - a0)


def test_every_format_measures_the_true_standstill(pair):
    _, truth, files = pair
    for name in ("before", "after"):
        start, end = truth[name]
        for fmt, period in FORMATS.items():
            (move,) = load_measurement(files[name][fmt]).moves
            # standstill within one sample period (and the truth's own 1 ms grid)
            assert move.end_s == pytest.approx(end, abs=period + TRUTH_GRID_S), (name, fmt)
            # the start behind the smooth setpoint filter is extrapolated from above the noise:
            # ~20 ms late on this robot, alike in every format and both programs
            assert 0.0 <= move.start_s - start <= 0.03, (name, fmt)


def test_the_measured_time_change_is_the_same_in_every_format_and_the_true_one(pair):
    _, truth, files = pair
    changes = {}
    for fmt in FORMATS:
        before, after = (load_measurement(files[n][fmt]).moves[0] for n in ("before", "after"))
        changes[fmt] = after.duration_s - before.duration_s
    true = _true_change(truth)
    assert changes["csv"] == pytest.approx(changes["kuka-trace"], abs=STEP)
    for fmt, period in FORMATS.items():
        assert changes[fmt] == pytest.approx(true, abs=period), (fmt, changes, true)


def test_check_gives_the_same_verdict_on_both_formats(pair):
    out, truth, files = pair
    reports = {fmt: check(load_measurement(files["before"][fmt]), load_measurement(files["after"][fmt]),
                          ORIG, out, nominal=True)
               for fmt in ("csv", "kuka-trace")}
    (csv,), (kuka,) = (reports[f].moves for f in ("csv", "kuka-trace"))
    assert csv.measured_change_s == pytest.approx(kuka.measured_change_s, abs=STEP)
    true = _true_change(truth)
    for move in (csv, kuka):
        assert move.measured_change_s == pytest.approx(true, abs=STEP)
        assert move.before.duration_s == pytest.approx(truth["before"][1] - truth["before"][0], abs=0.03)
    assert csv.verdict == kuka.verdict
    assert np.isfinite(csv.budget_s) and csv.budget_s == pytest.approx(kuka.budget_s, abs=0.001)


def test_the_standstill_tolerance_is_the_robot_descriptions(pair, tmp_path):
    """A description whose controller model stands still within 0.05 deg (an overlay) times the
    recordings to that: the end where the simulator's noise-free motion comes within 0.05 deg."""
    _, truth, files = pair
    overlay = tmp_path / "loose.toml"
    overlay.write_text('[overlay]\nbase = "kr210-r2700-2"\n\n[motion]\nstandstill_tolerance_deg = 0.05\n',
                       encoding="utf-8")
    for name in ("before", "after"):
        t, q, target = truth[name + "_clean"]
        true_end = t[np.flatnonzero(np.abs(q - target).max(axis=1) > 0.05)[-1] + 1]  # on the 4 ms grid
        for fmt in ("csv", "kuka-trace"):
            (loose,) = load_measurement(files[name][fmt], robot=overlay).moves
            (tight,) = load_measurement(files[name][fmt]).moves
            assert loose.end_s == pytest.approx(true_end, abs=STEP), (name, fmt)
            assert loose.end_s < tight.end_s - 0.01 and loose.start_s == tight.start_s


def test_a_recording_noisier_than_the_tolerance_stands_still_within_its_noise_and_says_so(pair, tmp_path):
    """Position noise of 0.008 deg (a coarse encoder, a shaking cell): standstill within 0.01 deg
    cannot be told from the noise, so it is timed within the noise, and the JSON says so; the
    CSV and the KUKA.Trace recording still agree, and the move ends no later than the truth."""
    from tools.synthetic_robot import Recording

    _, truth, files = pair
    t, q, _ = truth["before_clean"]
    noisy = q + np.random.default_rng(5).normal(0.0, 0.008, q.shape)
    table = load_measurement(files["before"]["csv"])
    rec = Recording(t, noisy, table.signals.tau[: len(t)])
    write_csv(tmp_path / "noisy.csv", rec)
    write_trace(tmp_path / "noisy", t, noisy, tau_nm=rec.tau_nm)
    csv, kuka = load_measurement(tmp_path / "noisy.csv"), load_measurement(tmp_path / "noisy")
    for m in (csv, kuka):
        (note,) = [a for a in m.assumptions if a.startswith("standstill within")]
        assert "not the model's 0.01 deg" in note
    assert csv.moves[0].duration_s == pytest.approx(kuka.moves[0].duration_s, abs=STEP)
    start, end = truth["before"]
    for m in (csv, kuka):
        assert end - 0.03 <= m.moves[0].end_s <= end + STEP and 0.0 <= m.moves[0].start_s - start <= 0.04
    assert not any(a.startswith("standstill within") for a in table.assumptions)
