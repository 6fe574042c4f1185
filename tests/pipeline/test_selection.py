"""Which moves are worked on and how a move that cannot be is reported."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.selection import SKIP_REASON

HOME = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"
LAST = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}"


def _cell(tmp_path, body: str):
    folder = tmp_path / "cell"
    folder.mkdir()
    (folder / "Cell.src").write_text("DEF Cell( )\n" + body + "END\n", encoding="ascii")
    (folder / "Cell.dat").write_text(
        f"DEFDAT Cell\nDECL E6AXIS XHOME={HOME}\nDECL E6AXIS XLAST={LAST}\nENDDAT\n", encoding="ascii")
    return folder


def _run(folder, *extra):
    result = CliRunner().invoke(cli, ["optimize", str(folder), "--dry-run", "--format", "json", *extra])
    return result.exit_code, json.loads(result.stdout)["moves"]


def test_flagged_move_that_cannot_be_done_fails_with_a_hint(tmp_path):
    folder = _cell(tmp_path, "LOOP\n  ;@krlopt duration=1.2\n  PTP XHOME\n  PTP XLAST\nENDLOOP\n")
    code, moves = _run(folder)
    assert code == 1
    (move,) = moves
    assert move["status"] == "failed"
    assert "start not known" in move["reason"] and ";@krlopt start=" in move["reason"]


def test_start_flag_names_the_start(tmp_path):
    folder = _cell(tmp_path, "LOOP\n  ;@krlopt duration=1.2 start=XLAST\n  PTP XHOME\n  PTP XLAST\nENDLOOP\n")
    code, moves = _run(folder)
    assert code == 0
    (move,) = moves
    assert move["status"] == "optimized"
    assert move["start"]["a1"] == -53.8 and move["end"]["a1"] == -7.61
    assert move["energy_initial_j"] > move["energy_optimized_j"]


def test_flagged_lin_fails_and_unflagged_unknown_start_is_skipped(tmp_path):
    folder = _cell(tmp_path, "PTP XLAST\n;@krlopt\nLIN XHOME\nPTP XLAST\n")
    code, moves = _run(folder, "--all-ptp")
    assert code == 1
    by_line = {m["line"]: m for m in moves}
    assert by_line[2]["status"] == "skipped" and "first motion" in by_line[2]["reason"]
    assert by_line[4]["status"] == "failed" and "only PTP" in by_line[4]["reason"]
    assert by_line[5]["status"] in ("optimized", "unchanged")


def test_skip_flag_leaves_the_move_alone_even_with_all_ptp(tmp_path):
    folder = _cell(tmp_path, "PTP XLAST\n;@krlopt skip\nPTP XHOME\n")
    code, moves = _run(folder, "--all-ptp")
    assert code == 0
    assert [m["line"] for m in moves] == [2, 4]
    assert moves[1]["status"] == "skipped" and ";@krlopt skip" in moves[1]["reason"]
    assert moves[1]["energy_initial_j"] is None  # listed, not simulated


def test_estimated_duration_follows_vel_and_the_pdat_acc(tmp_path):
    """Without duration=, the move takes as long as a synchronous PTP move at its VEL and ACC."""
    from krlopt.motion.duration import estimate_duration
    from krlopt.robot.description import load_robot

    folder = tmp_path / "cell"
    folder.mkdir()
    fold = (";FOLD PTP HOME Vel=50 % PDAT1 Tool[0] Base[0];%{PE}%R 8.3.48,%MKUKATPBASIS,%CMOVE,%VPTP,"
            "%P 1:PTP, 2:HOME, 3:, 5:50, 7:PDAT1\n$BWDSTART=FALSE\nPDAT_ACT=PPDAT1\nFDAT_ACT=FHOME\n"
            "BAS(#PTP_PARAMS,50)\nPTP XHOME\n;ENDFOLD\n")
    (folder / "Cell.src").write_text(f"DEF Cell( )\nPTP XLAST\n;@krlopt\n{fold}END\n", encoding="ascii")
    (folder / "Cell.dat").write_text(
        f"DEFDAT Cell\nDECL E6AXIS XHOME={HOME}\nDECL E6AXIS XLAST={LAST}\n"
        'DECL FDAT FHOME={TOOL_NO 0,BASE_NO 0,IPO_FRAME #BASE,POINT2[] " ",TQ_STATE FALSE}\n'
        "DECL PDAT PPDAT1={VEL 50.000,ACC 40.000,APO_DIST 100.000,APO_MODE #CDIS,GEAR_JERK 100.000,"
        "EXAX_IGN 0}\nENDDAT\n", encoding="ascii")
    code, moves = _run(folder)
    assert code == 0
    expected = estimate_duration(load_robot(), [-53.8, -70.34, 98.82, -69.87, -58.7, 55.7],
                                 [-7.61, -119.27, 88.49, 10.27, 32.41, -10.19], vel_percent=50,
                                 acc_percent=40)
    assert moves[0]["duration_s"] == pytest.approx(expected, abs=1e-6)
    assert moves[0]["duration_s"] > 1.9  # half speed, 40 % acceleration: well above 1.2 s


def test_vel_axis_assignments_of_hand_written_code_slow_the_move(tmp_path):
    """$VEL_AXIS[i] = v before a hand-written PTP: the smallest value is the move's VEL."""
    from krlopt.motion.duration import estimate_duration
    from krlopt.robot.description import load_robot

    body = "$VEL_AXIS[1] = 100\n$VEL_AXIS[2] = 40 ; slow\nPTP XLAST\n;@krlopt\nPTP XHOME\n"
    code, moves = _run(_cell(tmp_path, body))
    assert code == 0
    expected = estimate_duration(load_robot(), [-53.8, -70.34, 98.82, -69.87, -58.7, 55.7],
                                 [-7.61, -119.27, 88.49, 10.27, 32.41, -10.19], vel_percent=40)
    assert moves[0]["duration_s"] == pytest.approx(expected, abs=1e-6)
    assert moves[0]["speed_margin_min_deg_s"] >= 0


def test_start_flag_survives_a_second_run(tmp_path):
    """With ;@krlopt start=, the via krlopt wrote is recognised on the next run (unchanged)."""
    folder = _cell(tmp_path, "LOOP\n  ;@krlopt duration=1.2 start=XLAST\n  PTP XHOME\n  PTP XLAST\nENDLOOP\n")
    out, again = tmp_path / "out", tmp_path / "again"
    first = CliRunner().invoke(cli, ["optimize", str(folder), "-o", str(out), "--format", "json"])
    assert first.exit_code == 0, first.output
    second = CliRunner().invoke(cli, ["optimize", str(out), "-o", str(again), "--format", "json"])
    assert second.exit_code == 0, second.output
    (move,) = json.loads(second.stdout)["moves"]
    assert move["status"] == "unchanged" and "already written" in move["reason"]
    assert move["energy_initial_j"] == json.loads(first.stdout)["moves"][0]["energy_initial_j"]
    assert (out / "Cell.src").read_bytes() == (again / "Cell.src").read_bytes()


def test_scan_flags_what_optimize_works_on(tmp_path):
    """Same selection in both commands: skip honoured, krlopt's own via point not a move."""
    folder = _cell(tmp_path, "PTP XLAST\n;@krlopt skip\nPTP XHOME\nPTP XLAST\n;@krlopt\nPTP XHOME\n")
    out = tmp_path / "out"
    assert CliRunner().invoke(cli, ["optimize", str(folder), "-o", str(out)]).exit_code == 0
    for args in ([], ["--all-ptp"]):
        scan = CliRunner().invoke(cli, ["scan", str(out), "--format", "json", *args])
        motions = [m for p in json.loads(scan.stdout)["programs"] for m in p["motions"]]
        flagged = [m["line"] for m in motions if m["flagged"]]
        opt = CliRunner().invoke(cli, ["optimize", str(out), "--dry-run", "--format", "json", *args])
        worked_on = [m["line"] for m in json.loads(opt.stdout)["moves"] if m["reason"] != SKIP_REASON]
        assert flagged == worked_on, args


def test_a_program_failing_outside_its_moves_fails_alone(tmp_path, monkeypatch):
    """An exception outside the per-move handling (start analysis, selection, planning) used to
    leave process_program and end the whole batch with a traceback; now that file fails and
    the other programs are still worked on."""
    import krlopt.pipeline as pipeline
    from krlopt.batch import run_batch

    folder = _cell(tmp_path, ";@krlopt duration=1.2 start=XLAST\nPTP XHOME\n")
    (folder / "Bad.src").write_text("DEF Bad( )\nPTP XHOME\nEND\n", encoding="ascii")
    (folder / "Bad.dat").write_text(f"DEFDAT Bad\nDECL E6AXIS XHOME={HOME}\nENDDAT\n", encoding="ascii")
    real = pipeline.selected_motions

    def selected(program, *args):
        if program.name.upper() == "BAD":
            raise IndexError("a bug")
        return real(program, *args)

    monkeypatch.setattr(pipeline, "selected_motions", selected)
    batch = run_batch([folder], None, pipeline.Settings(dry_run=True), n_jobs=1, progress=False)
    assert [(m.program, m.status) for m in batch.moves] == [("Cell", "optimized")]
    bad = [f for f in batch.files if f.status == "failed"]
    assert [f.file for f in bad] == ["Bad.src"]
    assert "internal error: IndexError('a bug')" in bad[0].error["message"]
    assert batch.exit_code == 1
