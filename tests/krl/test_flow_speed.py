"""The PTP speed a move runs at, followed into the routines that set it (#24 defect 5): a speed
set in a subroutine or in the caller counts; where the analysis cannot tell it, the move is
not optimised and the reason says why (it was modelled at 100 % silently)."""

import json

from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.jointspace import speed_unknown, vel_percent
from krlopt.krl.flow import analyse_program
from krlopt.krl.parse import parse_program, parse_src
from krlopt.krl.tree import build_tree


def _program(tmp_path, text: str):
    path = tmp_path / "prog.src"
    path.write_text(text)
    program = parse_src(path)
    return program, {m.line: m for m in program.motions}


def test_a_speed_set_in_a_subroutine_counts_after_the_call(tmp_path):
    program, m = _program(tmp_path, "DEF prog( )\nPTP XP1\nslow( )\nPTP XP2\nfast( )\nPTP XP3\nEND\n"
                                    "DEF slow( )\nBAS(#PTP_PARAMS, 10)\nEND\n"
                                    "DEF fast( )\n$VEL_AXIS[1] = 30\n$VEL_AXIS[2] = 80\nEND\n")
    assert vel_percent(program, m[2]) == 100.0  # nothing set before: the written default
    assert vel_percent(program, m[4]) == 10.0  # was 100: slow() sets BAS(#PTP_PARAMS, 10)
    assert vel_percent(program, m[6]) == 10.0  # axes 3..6 keep 10 %, axis 1 is at 30, 2 at 80
    assert speed_unknown(m[4]) is None and "slow()" in m[4].speed.reason


def test_a_speed_computed_in_a_subroutine_is_not_known(tmp_path):
    _, m = _program(tmp_path, "DEF prog( )\nPTP XP1\nsetv(#fast)\nPTP XP2\nEND\n"
                              "DEF setv(v:IN)\nDECL INT v\nBAS(#PTP_PARAMS, pd.vel)\nEND\n")
    why = speed_unknown(m[4])
    assert why is not None and "setv()" in why and "BAS(#PTP_PARAMS, pd.vel)" in why


def test_paths_that_set_different_speeds_are_not_known(tmp_path):
    program, m = _program(tmp_path, "DEF prog( )\nPTP XP1\nIF $IN[1] THEN\n  BAS(#PTP_PARAMS, 20)\n"
                                    "ELSE\n  BAS(#PTP_PARAMS, 40)\nENDIF\nPTP XP2\nBAS(#PTP_PARAMS, 40)\n"
                                    "PTP XP3\nEND\n")
    assert "paths set different speeds" in speed_unknown(m[8])
    assert vel_percent(program, m[10]) == 40.0


def test_a_call_without_source_may_set_the_speed(tmp_path):
    _, m = _program(tmp_path, "DEF prog( )\nBAS(#PTP_PARAMS, 20)\nPTP XP1\nSetTool(2)\nPTP XP2\nEND\n")
    assert speed_unknown(m[3]) is None
    assert "SetTool()" in speed_unknown(m[5])


def test_the_callers_speed_reaches_the_callee_across_the_tree(tmp_path):
    (tmp_path / "main.src").write_text("DEF main( )\nBAS(#PTP_PARAMS, 25)\nPTP XHOME\nwork( )\nEND\n")
    (tmp_path / "work.src").write_text("DEF work( )\nPTP XP1\nEND\n")
    tree = build_tree([tmp_path])
    work = parse_program(tmp_path / "work.src")
    analyse_program(work, tree)
    assert vel_percent(work, work.motions[0]) == 25.0  # was 100


def test_optimize_skips_a_move_whose_speed_is_not_known(tmp_path):
    (tmp_path / "prog.src").write_text(
        "DEF prog( )\nPTP XP1\nsetv(1)\nPTP XP2\nEND\nDEF setv(v:IN)\nDECL INT v\n"
        "BAS(#PTP_PARAMS, v)\nEND\n")
    (tmp_path / "prog.dat").write_text("DEFDAT PROG\nDECL E6AXIS XP1={A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\n"
                                       "DECL E6AXIS XP2={A1 40,A2 -70,A3 100,A4 0,A5 15,A6 0}\nENDDAT\n")
    out = CliRunner().invoke(cli, ["optimize", str(tmp_path), "--all-ptp", "--dry-run", "--format", "json",
                                   "--no-progress"])
    doc = json.loads(out.output)
    [move] = [m for m in doc["moves"] if m["line"] == 4]
    assert move["status"] == "skipped" and "setv()" in move["reason"] and "speed not known" in move["reason"]


def test_corpus_setvel_makes_the_speed_unknown(corpus_dir):
    from krlopt.commands.scan import scan_paths

    doc = scan_paths([corpus_dir / "khrzysio__KRC4_test"], all_ptp=True)
    [prog] = [p for p in doc["programs"] if p["name"].endswith("ChangeStation")]
    move = next(m for m in prog["motions"] if m["line"] == 94)
    assert not move["speed_known"] and "after CALL SetVel() at line 91" in move["reason"]


def test_a_loose_folder_says_which_robot_and_speed_it_assumed(tmp_path):
    (tmp_path / "prog.src").write_text("DEF prog( )\nPTP XP1\nslow( )\nPTP XP2\nEND\n"
                                       "DEF slow( )\nBAS(#PTP_PARAMS, 30)\nEND\n")
    (tmp_path / "prog.dat").write_text("DEFDAT PROG\nDECL E6AXIS XP1={A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\n"
                                       "DECL E6AXIS XP2={A1 40,A2 -70,A3 100,A4 0,A5 15,A6 0}\nENDDAT\n")
    out = CliRunner().invoke(cli, ["optimize", str(tmp_path), "--all-ptp", "--dry-run", "--format", "json",
                                   "--no-progress"])
    [move] = [m for m in json.loads(out.output)["moves"] if m["line"] == 4]
    assert move["status"] != "skipped", move
    [note] = [n for n in move["notes"] if n.startswith("no machine data")]
    assert "kr210-r2700-2" in note and "VEL 30 % where slow() ends (CALL at line 3)" in note
