"""Cartesian points without Status and Turn: the controller keeps the configuration of the
position the motion starts from. optimize resolves such an end near the move's start
(jointspace.resolve_move); scan now does the same, and a start without them is the end of the
motion it comes from, resolved near that motion's start. Expected axes are chosen first and
the points written from the forward kinematics."""

import numpy as np

from krlopt.commands.scan import scan_paths
from krlopt.jointspace import resolve_move, resolve_start
from krlopt.krl.parse import parse_program
from krlopt.krl.tree import build_tree
from krlopt.robot.description import load_robot
from krlopt.robot.kinematics import forward, status_turn

XP1 = np.array([0.0, -90.0, 90.0, 0.0, 30.0, 0.0])
J1 = np.array([5.0, -85.0, 92.0, 3.0, 35.0, 4.0])
J2 = np.array([12.0, -80.0, 96.0, 6.0, 40.0, 9.0])


def _pose(desc, axes) -> str:
    p = forward(desc, axes)
    return "{" + ",".join(f"{k} {getattr(p, k.lower()):.6f}" for k in "XYZABC") + "}"  # no S, no T


def _cell(root):
    desc = load_robot(None)
    root.mkdir(parents=True, exist_ok=True)
    (root / "prog.src").write_text("DEF prog( )\nPTP XP1\nPTP XC1\nLIN XC2\nPTP XP1\nEND\n")
    (root / "prog.dat").write_text(
        "DEFDAT PROG\nDECL E6AXIS XP1={A1 0,A2 -90,A3 90,A4 0,A5 30,A6 0}\n"
        f"DECL POS XC1={_pose(desc, J1)}\nDECL POS XC2={_pose(desc, J2)}\nENDDAT\n")
    return desc


def test_an_end_without_status_resolves_near_the_start_as_optimize_does(tmp_path):
    desc = _cell(tmp_path)
    rows = {m["line"]: m for m in scan_paths([tmp_path], all_ptp=True)["programs"][0]["motions"]}
    assert rows[3]["start_known"] and rows[3]["end_known"], rows[3]["reason"]  # before: "N solutions"
    program = parse_program(tmp_path / "prog.src")
    program.tree = build_tree([tmp_path])
    move = resolve_move(desc, program, program.motions[1], None)
    np.testing.assert_allclose(move.end.axes, J1, atol=1e-6)


def test_a_start_without_status_follows_the_motions_before_it(tmp_path):
    """PTP XP1 ends where LIN XC2 ended, which started where PTP XC1 ended near XP1: each
    resolved near the one before keeps XP1's configuration and gives J1, then J2."""
    desc = _cell(tmp_path)
    program = parse_program(tmp_path / "prog.src")
    program.tree = build_tree([tmp_path])
    start = resolve_start(desc, program, program.motions[3], None)
    np.testing.assert_allclose(start.axes, J2, atol=1e-6)
    assert status_turn(desc, start.axes)[0] == status_turn(desc, XP1)[0]
    rows = {m["line"]: m for m in scan_paths([tmp_path], all_ptp=True)["programs"][0]["motions"]}
    assert rows[5]["start_known"] and rows[5]["end_known"]


def test_corpus_sobremesa_moves_resolve(corpus_dir, tmp_path):
    """luciagumbau228__TFG: SobreMesa/EntradaMesa have no Status and Turn; with Recoger()'s
    entry known (XHOME) its moves resolve one after the other, as optimize would take them."""
    path = tmp_path / "krlopt.toml"
    path.write_text('[[start]]\nroutine = "Recoger"\npoint = "XHOME"\n')
    doc = scan_paths([corpus_dir / "luciagumbau228__TFG"], all_ptp=True, hints_path=path)
    rows = {m["line"]: m for p in doc["programs"] if p["src"] and p["src"].endswith("Recoger.src")
            for m in p["motions"]}
    assert all(rows[line]["start_known"] and rows[line]["end_known"] for line in (6, 27, 28, 34, 56))


def test_the_ranking_counts_an_end_known_once_its_start_is(tmp_path):
    """The first move of main() goes to XC1 (no Status and Turn): its end is known only once
    the entry is. The ranking re-resolves ends on each re-run, so the entry's hint unlocks both
    moves (before: the end was resolved once, without the hints, and it unlocked one)."""
    desc = _cell(tmp_path)
    (tmp_path / "prog.src").write_text("DEF prog( )\nPTP XC1\nPTP XP1\nEND\n")
    (tmp_path / "$config.dat").write_text("DEFDAT $CONFIG\nDECL E6AXIS XHOME={A1 0,A2 -90,A3 90,A4 0,A5 30,"
                                          "A6 0}\nENDDAT\n")
    doc = scan_paths([tmp_path], all_ptp=True, blockers=True)
    first = doc["blockers"][0]
    assert first["hint"] == '[[start]]\nroutine = "prog"\npoint = "XHOME"\n' and first["unlocks_after"] == 2
    (tmp_path / "krlopt.toml").write_text(first["hint"])
    rows = [m for m in scan_paths([tmp_path], all_ptp=True)["programs"][0]["motions"]]
    assert all(m["start_known"] and m["end_known"] for m in rows) and desc is not None
