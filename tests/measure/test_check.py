"""`krlopt check`: forecast beside measured, per via point, on recordings of a stand-in robot
(tests/measure/trace_sim.py: sin^2-ramped synchronous moves, not krlopt's controller model)."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.measure.program import program_move
from krlopt.measure.trace_writer import write_trace
from tests.conftest import SAMPLES, palettieren_with_two_vias, tree_hash

from .trace_sim import SimMove, simulate


def _orig(out):
    """ORIG: samples/palettieren with XABLAGE an exact stop (tests/conftest.py palettieren_exact)."""
    return out.parent / "orig"


def _run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """ORIG with two via points (lines 9 and 16 of OUT, before the moves on lines 11 and 17)."""
    return palettieren_with_two_vias(tmp_path_factory.mktemp("check") / "out")


def _poses(out):
    a_before = program_move(_orig(out) / "Umsetzen.src", 10, None, _orig(out))
    b_before = program_move(_orig(out) / "Umsetzen.src", 15, None, _orig(out))
    a_after = program_move(out / "Umsetzen.src", 11, None, out)
    b_after = program_move(out / "Umsetzen.src", 17, None, out)
    assert a_after.via is not None and b_after.via is not None
    return a_before, b_before, a_after, b_after


def _recordings(tmp_path, out, prog=True, a_change=-0.15, b_change=+0.10):
    """BEFORE: move A (line 10), a move back, move B (line 15); AFTER: the via of each, then
    the move, planned ``a_change``/``b_change`` s longer in total than the original."""
    a, b, a2, b2 = _poses(out)
    plan_a, plan_b = 2.6, 1.4
    before = simulate([SimMove(a.end, plan_a, line=10), SimMove(b.start, 1.0, line=12),
                       SimMove(b.end, plan_b, line=15)], start_deg=a.start, module="UMSETZEN", seed=4)
    half_a, half_b = (plan_a + a_change) / 2, (plan_b + b_change) / 2
    after = simulate([SimMove(a2.via, half_a, pause_s=0.0, line=9), SimMove(a2.end, half_a, line=11),
                      SimMove(b.start, 1.0, line=13),
                      SimMove(b2.via, half_b, pause_s=0.0, line=16), SimMove(b2.end, half_b, line=17)],
                     start_deg=a.start, module="UMSETZEN", seed=5)
    for name, sim in (("before", before), ("after", after)):
        write_trace(tmp_path / name, sim.t, sim.q_deg, sim.tau_nm, sim.events, prog=prog)
    return tmp_path / "before", tmp_path / "after"


@pytest.mark.parametrize("prog", [True, False], ids=["motion-info", "pose"])
def test_verdicts_exit_3_and_the_report_revert_reads(out, tmp_path, prog):
    before, after = _recordings(tmp_path, out, prog=prog)
    report = tmp_path / "check.json"
    result = _run("check", before, after, "--orig", _orig(out), "--out", out, "--report", report)
    assert result.exit_code == 3, result.output
    text = result.stdout
    assert "kept" in text and "over the" in text and ": revert" in text
    doc = json.loads(report.read_text())
    assert doc["report"] == "krlopt check"
    by_line = {m["line"]: m for m in doc["moves"]}
    a, b = by_line[11], by_line[17]
    assert a["verdict"] == "kept" and b["verdict"] == "revert"
    assert a["before"]["matched_by"] == ("motion info" if prog else "pose")
    # the forecast is optimize's (its report on OUT, --nominal: 2.695 s -> -0.017 s for the via it
    # wrote, 1.428 s -> +0.074 s for the hand-placed one it reports as already written)
    assert a["forecast_before_s"] == pytest.approx(2.695, abs=0.002)
    assert a["forecast_change_s"] == pytest.approx(-0.017, abs=0.002)
    assert b["forecast_before_s"] == pytest.approx(1.428, abs=0.002)
    assert b["forecast_change_s"] == pytest.approx(0.074, abs=0.002)
    # measured: the simulator's plan change, plus the via motion's start delay (20-80 ms)
    assert -0.15 < a["measured_change_s"] < -0.03
    assert 0.10 < b["measured_change_s"] < 0.22
    assert b["budget_s"] == pytest.approx(0.02 * b["before"]["duration_s"])
    assert f"{b['measured_change_s']:+.3f} s, over the {b['budget_s']:.3f} s tolerance: revert" in b["reason"]
    assert doc["revert"] == [{"file": "Umsetzen.src", "via_point": "XViaJustOptUp2", "line": 17}]
    # revert --from-check takes out exactly that one
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    done = _run("revert", copy, "--from-check", report)
    assert done.exit_code == 0, done.output
    src = (copy / "Umsetzen.src").read_text()
    assert "XViaJustOptUp2" not in src and "XViaJustOptUp " in src


def test_all_kept_exits_0_with_json(out, tmp_path):
    before, after = _recordings(tmp_path, out, a_change=-0.15, b_change=-0.12)
    result = _run("check", before, after, "--orig", _orig(out), "--out", out, "--format", "json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert [m["verdict"] for m in doc["moves"]] == ["kept", "kept"] and doc["revert"] == []
    assert all(m["measured_saving_j"] is not None for m in doc["moves"])


def test_slack_widens_the_budget(out, tmp_path):
    before, after = _recordings(tmp_path, out)
    result = _run("check", before, after, "--orig", _orig(out), "--out", out, "--slack", "0.3")
    assert result.exit_code == 0, result.output


def test_a_move_missing_from_a_recording_is_said(out, tmp_path):
    a, b, a2, b2 = _poses(out)
    sim = simulate([SimMove(a.end, 2.6, line=10)], start_deg=a.start, module="UMSETZEN")
    _, after = _recordings(tmp_path, out)
    write_trace(tmp_path / "only_a", sim.t, sim.q_deg, sim.tau_nm, sim.events)
    before_hash = tree_hash(out)
    result = _run("check", tmp_path / "only_a", after, "--orig", _orig(out), "--out", out)
    assert result.exit_code == 1, result.output
    assert "not found in the before recording" in result.stdout
    assert tree_hash(out) == before_hash


def test_the_thesis_cell_pair_by_fold_header_lines(tmp_path):
    """samples/traces/kuka on the thesis cell: check says revert, matching by the motion info
    also where the recording names the inline form's first line instead of the statement's."""
    kuka = SAMPLES / "traces" / "kuka"
    cell = SAMPLES / "kleben_seitenwand"
    out = tmp_path / "out"
    # the pair recorded the nominal via (samples/traces/make_kuka_trace.py): OUT must hold that one
    assert _run("optimize", cell, "-o", out, "--no-progress", "--jobs", "1", "--nominal").exit_code == 0
    for name, lines in (("thesis_before", {"78": "72"}), ("thesis_after", {"76": "71", "85": "79"})):
        for path in kuka.glob(name + "_*"):
            data = path.read_bytes()
            if path.name.endswith("PROG.TXT"):
                for old, new in lines.items():
                    data = data.replace(f"LINE: {old}\r\n".encode(), f"LINE: {new}\r\n".encode())
            (tmp_path / path.name).write_bytes(data)
    result = _run("check", tmp_path / "thesis_before", tmp_path / "thesis_after", "--orig", cell,
                  "--out", out, "--format", "json")
    assert result.exit_code == 3, result.output
    (move,) = json.loads(result.stdout)["moves"]
    assert move["before"]["matched_by"] == move["after"]["matched_by"] == "motion info"
    assert move["orig_line"] == 78 and move["line"] == 85 and move["verdict"] == "revert"
    assert move["measured_change_s"] > 0.2
    # measure --program on the via program: the via and its move, blended, compared as one
    doc = json.loads(CliRunner().invoke(cli, ["measure", str(kuka / "thesis_after"), "--program",
                                              str(out / "KlebenSeitenwand.src"), "--line", "85", "--root",
                                              str(out), "--format", "json"]).stdout)
    assert doc["compare"]["move"] == 1 and doc["compare"]["joined_with"] == 2
    assert doc["compare"]["pose_error_deg"] < 0.1


def test_the_forecast_carries_its_range_over_the_controller_variants(tmp_path):
    """check forecasts over the same variant set as optimize: the nominal via of the thesis cell
    costs +0.029 s in the default model and about +0.42 s in the wrist-capped variant (the figure
    the motion study gives for it); --nominal forecasts with the default model alone."""
    cell, traces = SAMPLES / "kleben_seitenwand", SAMPLES / "traces" / "kuka"
    out = tmp_path / "out"
    runner = CliRunner()
    optimized = runner.invoke(cli, ["optimize", str(cell), "-o", str(out), "--nominal", "--no-progress"])
    assert optimized.exit_code == 0
    args = ["check", str(traces / "thesis_before"), str(traces / "thesis_after"),
            "--orig", str(cell), "--out", str(out), "--format", "json"]
    robust = json.loads(runner.invoke(cli, args).stdout)["moves"][0]
    nominal = json.loads(runner.invoke(cli, [*args, "--nominal"]).stdout)["moves"][0]
    low, high = robust["forecast_change_range_s"]
    assert low <= robust["forecast_change_s"] <= high
    assert high == pytest.approx(0.42, abs=0.01) and len(robust["variants"]) == 8
    assert nominal["forecast_change_range_s"] is None
    assert nominal["forecast_change_s"] == pytest.approx(robust["forecast_change_s"])


def test_a_recording_of_another_via_point_is_not_compared(tmp_path):
    """samples/traces/kuka's AFTER recording ran the nominal via (--nominal); OUT optimised by the
    robust default holds another via on the same lines (A4 -34 against -69 deg): matched by line
    alone it was compared and judged, now it is named as a recording of another via point, to
    re-record, and check exits 1 (not "all kept"). The recording of the same via passes its pose
    check: within 0.4 deg of where the blend may begin, against a resolution of about 0.75 deg."""
    cell, traces = SAMPLES / "kleben_seitenwand", SAMPLES / "traces" / "kuka"
    runner = CliRunner()
    for name, extra in (("robust", []), ("nominal", ["--nominal"])):
        assert runner.invoke(cli, ["optimize", str(cell), "-o", str(tmp_path / name), "--no-progress",
                                   *extra]).exit_code == 0
    args = ["check", str(traces / "thesis_before"), str(traces / "thesis_after"), "--orig", str(cell),
            "--format", "json", "--nominal"]
    other = json.loads(runner.invoke(cli, [*args, "--out", str(tmp_path / "robust")]).stdout)["moves"][0]
    same = json.loads(runner.invoke(cli, [*args, "--out", str(tmp_path / "nominal")]).stdout)["moves"][0]
    assert other["verdict"] == "re-record" and other["after"] is None
    assert "the recording's via is not this program's via: re-record" in other["reason"]
    assert other["via_pose"]["passes_deg"] > 10 * other["via_pose"]["tolerance_deg"]
    assert same["verdict"] == "revert" and same["after"] is not None
    # C_DIS 500: the TCP comes within 500 mm at 63 % of the way, after the middle
    assert same["via_pose"]["ok"] and 0.6 < same["via_pose"]["fraction"] < 0.65
    assert same["via_pose"]["passes_deg"] < 0.4 < same["via_pose"]["tolerance_deg"] < 0.8
    table = [a for a in args if a not in ("--format", "json")]
    result = runner.invoke(cli, [*table, "--out", str(tmp_path / "robust")])
    assert result.exit_code == 1 and "0 kept, 0 to revert, 1 to re-record" in result.stdout


def test_a_recording_of_an_earlier_via_of_the_same_name_is_re_record(out, tmp_path):
    """The stale pair of stop 23: the AFTER recording ran a via point of the same name and line
    2 deg away on A1 (optimize had moved it since). Its path stays within 5 deg of OUT's, so the
    former path test judged it "kept" (exit 0); by the via's pose it is another via: re-record,
    exit 1. The recording of OUT's own via is still kept."""
    a, b, a2, b2 = _poses(out)
    plan_a, plan_b = 2.6, 1.4
    before = simulate([SimMove(a.end, plan_a, line=10), SimMove(b.start, 1.0, line=12),
                       SimMove(b.end, plan_b, line=15)], start_deg=a.start, module="UMSETZEN", seed=4)
    stale = a2.via + np.array([2.0, 0, 0, 0, 0, 0])
    half_a, half_b = (plan_a - 0.15) / 2, (plan_b - 0.12) / 2
    after = simulate([SimMove(stale, half_a, pause_s=0.0, line=9), SimMove(a2.end, half_a, line=11),
                      SimMove(b.start, 1.0, line=13),
                      SimMove(b2.via, half_b, pause_s=0.0, line=16), SimMove(b2.end, half_b, line=17)],
                     start_deg=a.start, module="UMSETZEN", seed=5)
    for name, sim in (("before", before), ("after", after)):
        write_trace(tmp_path / name, sim.t, sim.q_deg, sim.tau_nm, sim.events)
    result = _run("check", tmp_path / "before", tmp_path / "after", "--orig", _orig(out), "--out", out,
                  "--format", "json")
    assert result.exit_code == 1, result.output
    by_line = {m["line"]: m for m in json.loads(result.stdout)["moves"]}
    assert by_line[11]["verdict"] == "re-record" and "re-record" in by_line[11]["reason"]
    assert by_line[17]["verdict"] == "kept"
    # how far the stale run misses: its line to the via points 2 deg off on A1, so at the
    # fraction where the blend may begin it is at most that fraction of 2 deg away
    pose = by_line[11]["via_pose"]
    assert pose["tolerance_deg"] < pose["passes_deg"] <= 2.0 * pose["fraction"] + 1e-3


def test_a_blended_end_is_forecast_until_the_next_motion_starts(tmp_path):
    """XABLAGE ends C_PTP into PTP XZWISCHEN (samples/palettieren): optimize times it until that
    motion starts (1.239 s, #25 item 2), and check's forecast of the move is optimize's own, not
    its standstill; the rewritten move with a via point is timed the same way."""
    from krlopt.measure.check import check
    from krlopt.measure.load import load_measurement
    from krlopt.measure.program import forecast

    orig, out, rec = _xablage_with_a_via(tmp_path)
    report = _run("optimize", orig, "--all-ptp", "--nominal", "-o", tmp_path / "opt", "--no-progress",
                  "--jobs", "1", "--format", "json")
    (planned,) = [m for m in json.loads(report.stdout)["moves"]
                  if m["file"].endswith("Umsetzen.src") and m["line"] == 10]
    assert planned["duration_kind"] == "to_next_motion"
    move = program_move(orig / "Umsetzen.src", 10, None, orig)
    recording = load_measurement(rec)
    (checked,) = check(recording, recording, orig, out, nominal=True).moves
    assert checked.forecast_duration_kind == "to_next_motion"
    assert checked.forecast_before_s == pytest.approx(planned["duration_before_s"], abs=1e-3)
    standstill = forecast(move).duration_s  # the move timed without its next motion: to standstill
    assert standstill > checked.forecast_before_s + 0.5
    rewritten = program_move(out / "Umsetzen.src", checked.line, None, out)
    assert checked.forecast_after_s < forecast(rewritten).duration_s - 0.3


def _xablage_with_a_via(tmp_path):
    """ORIG: samples/palettieren (XABLAGE ends C_PTP into PTP XZWISCHEN); OUT: ORIG with a via
    point at the midpoint of XABLAGE; a recording of XABLAGE (motion info, 12 ms steps)."""
    from krlopt.emit.plan import plan_via_points
    from krlopt.emit.write import write_atomic
    from krlopt.krl.parse import parse_program

    orig, out = tmp_path / "orig", tmp_path / "out"
    shutil.copytree(SAMPLES / "palettieren", orig)
    shutil.copytree(orig, out)
    move = program_move(orig / "Umsetzen.src", 10, None, orig)
    program = parse_program(out / "Umsetzen.src")
    (motion,) = [m for m in program.motions if m.line == 10]
    edit = plan_via_points(program, [(motion, [float(x) for x in (move.start + move.end) / 2])])
    write_atomic(out / "Umsetzen.src", edit.src_bytes)
    write_atomic(program.dat.source.path, edit.dat_bytes)
    sim = simulate([SimMove(move.end, 1.2, line=10)], start_deg=move.start, module="UMSETZEN")
    write_trace(tmp_path / "rec", sim.t, sim.q_deg, sim.tau_nm, sim.events)
    return orig, out, tmp_path / "rec"


def test_measure_program_forecasts_a_blended_end_as_check_does(tmp_path):
    """`measure --program` times XABLAGE (C_PTP into PTP XZWISCHEN) until XZWISCHEN starts, as
    check does; it timed it to standstill (2.695 s against check's 1.239 s). The figure is the
    controller's motion of the two-motion program XABLAGE C_PTP -> XZWISCHEN, built here from
    the written points."""
    from krlopt.measure.check import check
    from krlopt.measure.load import load_measurement
    from krlopt.motion.base import NextMotion, PtpSegment
    from krlopt.motion.controller import ControllerMotion
    from krlopt.motion.simulate import DEFAULT_STEP_S, simulate_motion
    from krlopt.motion.timing import TO_NEXT_MOTION, move_duration
    from krlopt.robot.dynamics import build_dynamics

    orig, out, rec = _xablage_with_a_via(tmp_path)
    (checked,) = check(load_measurement(rec), load_measurement(rec), orig, out, nominal=True).moves
    result = _run("measure", rec, "--program", orig / "Umsetzen.src", "--line", 10, "--format", "json")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    assert cmp["forecast_duration_kind"] == checked.forecast_duration_kind == TO_NEXT_MOTION
    assert cmp["simulated_duration_s"] == pytest.approx(checked.forecast_before_s, abs=1e-6)

    ablage = program_move(orig / "Umsetzen.src", 10, None, orig)
    zwischen = program_move(orig / "Umsetzen.src", 12, None, orig)  # PTP XZWISCHEN, an exact stop
    into = NextMotion("line 12: PTP XZWISCHEN",
                      PtpSegment(zwischen.end, zwischen.vel_percent, zwischen.acc_percent))
    segments = [PtpSegment(ablage.end, ablage.vel_percent, ablage.acc_percent, ablage.approx, into)]
    dyn = build_dynamics(None, payload=ablage.context.load)
    run = simulate_motion(dyn, ControllerMotion.from_description(dyn.desc), ablage.start, segments,
                          DEFAULT_STEP_S)
    assert cmp["simulated_duration_s"] == pytest.approx(move_duration(run), abs=1e-6)
    assert run.duration_s > cmp["simulated_duration_s"] + 1.0  # to standstill: what it printed before

    text = _run("measure", rec, "--program", orig / "Umsetzen.src", "--line", 10).stdout
    assert f"simulated {cmp['simulated_duration_s']:.3f} s until the next motion starts" in text


def test_measure_program_keeps_an_exact_stop_to_standstill(tmp_path):
    """XZWISCHEN (line 12) is an exact stop: its forecast is the controller's run to standstill,
    bit for bit what `measure --program` gave before blended ends were timed to the next motion."""
    from krlopt.measure.load import load_measurement
    from krlopt.measure.program import program_segments
    from krlopt.motion.controller import ControllerMotion
    from krlopt.motion.simulate import simulate_motion
    from krlopt.motion.timing import TO_STANDSTILL
    from krlopt.robot.dynamics import build_dynamics

    orig = tmp_path / "orig"
    shutil.copytree(SAMPLES / "palettieren", orig)
    move = program_move(orig / "Umsetzen.src", 12, None, orig)
    assert not move.approx.blends
    sim = simulate([SimMove(move.end, 1.0, line=12)], start_deg=move.start, module="UMSETZEN")
    write_trace(tmp_path / "rec", sim.t, sim.q_deg, sim.tau_nm, sim.events)
    result = _run("measure", tmp_path / "rec", "--program", orig / "Umsetzen.src", "--line", 12,
                  "--format", "json")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    dyn = build_dynamics(None, payload=move.context.load)
    run = simulate_motion(dyn, ControllerMotion.from_description(dyn.desc), move.start,
                          program_segments(move), load_measurement(tmp_path / "rec").signals.dt)
    assert cmp["forecast_duration_kind"] == TO_STANDSTILL
    assert cmp["simulated_duration_s"] == float(run.duration_s)
    assert cmp["simulated_j"]["dc-bus"] == float(run.energies["dc-bus"])


def test_where_a_blend_may_begin_on_the_line():
    """The earliest blend start of krlopt.measure.via_pose, against the rules it encodes
    (domain.md section 8), computed here independently: an exact stop is reached (1); C_PTP
    begins where the leading axis has CPTP % of $APO_DIS_PTP to go, never before the middle;
    C_DIS where the flange is within APO_DIST mm of the target (the kinematics' own forward
    transform), never before the middle; C_VEL (speed, not pose) at the middle."""
    from krlopt.measure.via_pose import earliest_blend_fraction
    from krlopt.motion.base import Approximation
    from krlopt.motion.controller import motion_parameters
    from krlopt.robot.description import load_robot
    from krlopt.robot.kinematics import tcp_positions

    desc = load_robot(None)
    start = np.array([-60.0, -80.0, 100.0, -60.0, -50.0, 50.0])
    via = np.array([30.0, -100.0, 95.0, 0.0, 10.0, 0.0])
    assert earliest_blend_fraction(desc, start, via, Approximation()) == 1.0
    assert earliest_blend_fraction(desc, start, via, Approximation("cvel", 50)) == 0.5
    par = motion_parameters(desc)
    lead = int(np.argmax(np.abs(via - start) / par.speed_deg_s))
    expected = 1 - 0.1 * par.apo_dis_ptp_deg[lead] / abs(via[lead] - start[lead])
    assert expected > 0.5
    assert earliest_blend_fraction(desc, start, via, Approximation("cptp", 10)) == pytest.approx(expected)
    assert earliest_blend_fraction(desc, start, via, Approximation("cptp", 100)) == 0.5
    s = earliest_blend_fraction(desc, start, via, Approximation("cdis", 200))
    assert s > 0.5
    at, end = tcp_positions(desc, np.array([start + s * (via - start), via]))
    assert np.linalg.norm(at - end) == pytest.approx(200, abs=2)
    assert earliest_blend_fraction(desc, start, via, Approximation("cdis", 5000)) == 0.5
    assert earliest_blend_fraction(desc, start, via, Approximation("cdis", 200), tool_known=False) == 0.5


def test_a_blended_end_without_motion_info_says_why_it_is_not_split(tmp_path):
    """XABLAGE ends C_PTP into XZWISCHEN (line 12): recorded without motion info (KUKA.Trace
    without _PROG.TXT) the two motions run without a standstill between them and are one recorded
    move. check does not split them by pose (the next motion's start is not in the axis
    positions) and says so, naming the blend, the next motion and the recording that would do."""
    orig, out, _ = _xablage_with_a_via(tmp_path)
    move = program_move(orig / "Umsetzen.src", 10, None, orig)
    zwischen = program_move(orig / "Umsetzen.src", 12, None, orig)
    rewritten = program_move(out / "Umsetzen.src", 11, None, out)
    poses = {"before": [move.start, move.end, zwischen.end],
             "after": [move.start, rewritten.via, move.end, zwischen.end]}
    for name, points in poses.items():
        t, q = _blended_run(points)
        write_trace(tmp_path / name, t, q, None, prog=False)
    result = _run("check", tmp_path / "before", tmp_path / "after", "--orig", orig, "--out", out,
                  "--format", "json", "--nominal")
    assert result.exit_code == 1, result.output
    (checked,) = json.loads(result.stdout)["moves"]
    assert checked["verdict"] == "not recorded"
    reason = checked["reason"]
    assert "not found in the before and after recording" in reason
    assert "its end blends (C_PTP" in reason and "XZWISCHEN" in reason and "no motion info" in reason
    assert "record it with KUKA.Trace and its _PROG.TXT" in reason


def _blended_run(points, duration=1.0, switch=0.6, step=0.002):
    """A stand-in for blended PTP motions through ``points``: each motion a synchronous
    rest-to-rest profile (trace_sim.profile), the next one starting at ``switch`` of the last,
    their displacements summed (no standstill between them), at rest 0.3 s before and after."""
    from .trace_sim import profile

    begins = 0.3 + switch * duration * np.arange(len(points) - 1)
    t = np.arange(0.0, begins[-1] + duration + 0.6, step)
    q = np.tile(np.asarray(points[0], float), (len(t), 1))
    for begin, a, b in zip(begins, points, points[1:], strict=False):
        q = q + (np.asarray(b) - np.asarray(a)) * profile((t - begin) / duration)[:, None]
    return t, q


def test_an_exact_stop_via_must_be_reached_within_the_recordings_resolution():
    """An exact-stop via is reached at rest: a run that stops on it passes; one that stops 0.1 deg
    away on A2 (ten times the 0.01 deg standstill tolerance, with no travel at rest) misses it,
    though it would pass the blend's allowance of a C_DIS via."""
    from krlopt.measure.via_pose import via_pose_check
    from krlopt.motion.base import Approximation
    from krlopt.robot.description import load_robot

    from .trace_sim import profile

    desc = load_robot(None)
    start, via = np.array([0.0, -90.0, 90.0, 0.0, 30.0, 0.0]), np.array([40.0, -70.0, 80.0, 20.0, 10.0, 30.0])
    u = np.concatenate([profile(np.linspace(0, 1, 300)), np.ones(50)])

    def run(to):
        return start + (to - start) * u[:, None]

    off = via + np.array([0, 0.1, 0, 0, 0, 0])
    exact = Approximation()
    assert via_pose_check(run(via), start, via, exact, desc, noise_deg=0.01).ok
    missed = via_pose_check(run(off), start, via, exact, desc, via_point="XVia", noise_deg=0.01)
    assert not missed.ok and missed.fraction == 1.0
    assert missed.tolerance_deg < 0.03 < missed.passes_deg <= 0.1 + 1e-9
    assert "OUT's XVia (an exact stop: the via itself)" in missed.reason()
    blended = via_pose_check(run(off), start, via, Approximation("cdis", 500), desc, noise_deg=0.01)
    assert blended.via_distance_deg < blended.via_allowance_deg
