"""A backup tree's index: routine summaries across files, GLOBAL points in any .dat,
$config.dat wherever it is, array entries, assigned points; and that scan and optimize use it."""

import json

import numpy as np
from click.testing import CliRunner

from krlopt.batch import collect_inputs, program_jobs
from krlopt.cli import cli
from krlopt.jointspace import resolve_end, resolve_start
from krlopt.krl.flow import analyse_program
from krlopt.krl.parse import parse_program
from krlopt.krl.tree import build_tree
from krlopt.robot.description import load_robot


def _axis(*a) -> str:
    return "{" + ",".join(f"A{i} {v}" for i, v in enumerate(a, start=1)) + "}"


HOME = (0, -90, 90, 0, 0, 0)
ST1 = (10, -80, 95, 0, 20, 0)
ST2 = (40, -70, 100, 0, 15, 0)
PARK_MAIN = (1, -91, 91, 1, 1, 1)  # a point of the same name in the caller's .dat: must not be used
PARK_OTHER = (-30, -85, 88, 0, 30, 0)
ARR3 = (5, -75, 85, 0, 25, 0)

MAIN = """DEF main( )
  PTP XHOME
  IF $IN[1] THEN
    PTP XST1
  ELSE
    PTP XST1
  ENDIF
  PTP XST2
  park()
  PTP XTRANS
  xTRANS = XST2
  PTP xTRANS
  xTRANS.A1 = 55
  PTP xTRANS
  PTP P[3]
  PTP XHOME
END
"""


def _backup(tmp_path):
    krc = tmp_path / "KRC" / "R1"
    (krc / "Program").mkdir(parents=True)
    (krc / "System").mkdir(parents=True)
    (krc / "Program" / "main.src").write_text(MAIN)
    (krc / "Program" / "main.dat").write_text(
        "DEFDAT MAIN\n"
        f"DECL E6AXIS XPARK={_axis(*PARK_MAIN)}\n"
        f"DECL E6AXIS XTRANS={_axis(*ST1)}\n"
        "DECL E6AXIS P[10]\n"
        f"P[3]={_axis(*ARR3)}\n"
        "ENDDAT\n")
    (krc / "Program" / "park.src").write_text("GLOBAL DEF park( )\n  PTP XPARK\nEND\n")
    (krc / "Program" / "park.dat").write_text(
        f"DEFDAT PARK\nDECL E6AXIS XPARK={_axis(*PARK_OTHER)}\nENDDAT\n")
    (krc / "Program" / "points.dat").write_text(
        "DEFDAT POINTS PUBLIC\n"
        f"DECL GLOBAL E6AXIS XST1={_axis(*ST1)}\n"
        f"DECL GLOBAL E6AXIS XST2={_axis(*ST2)}\n"
        "ENDDAT\n")
    (krc / "System" / "$config.dat").write_text(
        f"DEFDAT $CONFIG\nDECL E6AXIS XHOME={_axis(*HOME)}\nENDDAT\n")
    return tmp_path, krc / "Program" / "main.src"


def _analysed(tmp_path):
    root, src = _backup(tmp_path)
    tree = build_tree([root])
    program = parse_program(src)
    program.tree = tree
    analyse_program(program, tree)
    return program


def test_starts_and_points_across_the_backup(tmp_path):
    program = _analysed(tmp_path)
    desc = load_robot(None)
    by_line = {m.line: m for m in program.motions}

    def start(line):
        return resolve_start(desc, program, by_line[line], None).axes

    def end(line):
        return resolve_end(desc, program, by_line[line], None)[0].axes

    assert not by_line[2].start.known  # the program's first move starts anywhere
    assert np.allclose(end(2), HOME)  # XHOME from KRC/R1/System/$config.dat
    assert np.allclose(start(4), HOME) and np.allclose(start(6), HOME)
    assert np.allclose(end(4), ST1)  # GLOBAL point of points.dat
    assert np.allclose(start(8), ST1)  # both branches end at XST1
    # park() in park.src ends at park.dat's XPARK, not at main.dat's point of the same name
    assert by_line[10].start.known and np.allclose(start(10), PARK_OTHER)
    assert np.allclose(end(12), ST2)  # xTRANS = XST2 just before the move
    assert np.allclose(start(14), ST2)
    assert np.allclose(end(14), (55,) + ST2[1:])  # xTRANS.A1 = 55 on the propagated value
    assert np.allclose(start(15), (55,) + ST2[1:])
    assert np.allclose(end(15), ARR3)  # P[3] entry of the array P[10]
    assert np.allclose(start(16), ARR3)


def test_tree_index_is_picklable_and_summarises_routines(tmp_path):
    import pickle

    root, _ = _backup(tmp_path)
    tree = pickle.loads(pickle.dumps(build_tree([root])))
    park = next(rid for rid in tree.flow.summaries if rid.endswith("::PARK"))
    [end] = tree.flow.summaries[park]
    assert end.kind == "point" and end.key == "XPARK" and end.scope.endswith("park.src")


def test_scan_json_has_start_fields(tmp_path):
    root, _ = _backup(tmp_path)
    result = CliRunner().invoke(cli, ["scan", str(root), "--format", "json", "--all-ptp"])
    doc = json.loads(result.stdout)
    [main] = [p for p in doc["programs"] if p["name"] == "main"]
    rows = {r["line"]: r for r in main["motions"]}
    assert rows[4]["start_known"] and rows[4]["start_point"] == "XHOME" and rows[4]["start_line"] == 2
    assert rows[2]["start_point"] is None and rows[2]["start_line"] is None
    assert rows[10]["start_known"] and rows[10]["start_point"] == "XPARK"
    assert all(r["start_known"] and r["end_known"] for line, r in rows.items() if line != 2)


def test_scan_start_candidates(tmp_path):
    (tmp_path / "a.src").write_text("DEF a( )\nPTP XP1\nIF $IN[1] THEN\nPTP XP2\nENDIF\nPTP XP3\nEND\n")
    (tmp_path / "a.dat").write_text("DEFDAT A\n" + "".join(
        f"DECL E6AXIS XP{i}={_axis(i, -90, 90, 0, 0, 0)}\n" for i in (1, 2, 3)) + "ENDDAT\n")
    doc = json.loads(CliRunner().invoke(cli, ["scan", str(tmp_path), "--format", "json"]).stdout)
    row = doc["programs"][0]["motions"][2]
    assert not row["start_known"] and row["start_candidates"] == ["XP1", "XP2"]
    assert "XP1 after line 2" in row["reason"] and "XP2 after line 4" in row["reason"]


def test_optimize_jobs_carry_the_tree(tmp_path):
    from krlopt.pipeline import Settings, process_program

    root, src = _backup(tmp_path)
    jobs = program_jobs(collect_inputs([root], []), [root], None)
    [job] = [j for j in jobs if j.name == "main"]
    assert job.tree is not None
    outcome = process_program(job, Settings(all_ptp=True, dry_run=True))
    by_line = {m.line: m for m in outcome.moves}
    # the move after park() starts where park.src leaves the robot: optimised, not skipped
    assert by_line[10].start is not None and np.allclose(list(by_line[10].start.values()), PARK_OTHER)
    assert "start not known" not in (by_line[8].reason or "")


def test_config_option_and_global_decl_order(tmp_path):
    (tmp_path / "cell").mkdir()
    (tmp_path / "cell" / "go.src").write_text("DEF go( )\nPTP HOME\nPTP XPICK\nPTP HOME\nEND\n")
    (tmp_path / "cell" / "shared.dat").write_text(
        f"DEFDAT SHARED PUBLIC\nGLOBAL DECL E6AXIS XPICK={_axis(*ST1)}\nENDDAT\n")
    elsewhere = tmp_path / "elsewhere.dat"  # given with --config, outside the tree
    elsewhere.write_text(f"DEFDAT $CONFIG\nDECL AXIS HOME={_axis(*HOME)}\nENDDAT\n")
    doc = json.loads(CliRunner().invoke(cli, ["scan", str(tmp_path / "cell"), "--format", "json", "--all-ptp",
                                              "--config", str(elsewhere)]).stdout)
    rows = {r["line"]: r for r in doc["programs"][0]["motions"]}
    assert rows[2]["end_known"] and rows[3]["start_point"] == "HOME" and rows[3]["start_known"]
    assert rows[4]["start_point"] == "XPICK" and rows[4]["start_known"] and rows[4]["end_known"]
    without = json.loads(CliRunner().invoke(cli, ["scan", str(tmp_path / "cell"), "--format", "json",
                                                  "--all-ptp"]).stdout)
    row = without["programs"][0]["motions"][0]
    assert not row["end_known"] and "HOME" in row["reason"]


def test_global_interrupt_declared_in_another_file(tmp_path):
    (tmp_path / "cell.src").write_text("DEF cell( )\nGLOBAL INTERRUPT DECL 7 WHEN $IN[7] DO flee( )\n"
                                       "go()\nEND\nDEF flee( )\nBRAKE\nPTP XAWAY\nRESUME\nEND\n")
    (tmp_path / "go.src").write_text("DEF go( )\nPTP XP1\nINTERRUPT ON 7\nPTP XP2\nEND\n")
    tree = build_tree([tmp_path])
    program = parse_program(tmp_path / "go.src")
    analyse_program(program, tree)
    xp2 = program.motions[1].start
    assert not xp2.known and "interrupt 7" in xp2.reason and "flee()" in xp2.reason
    assert "XAWAY" in xp2.reason


def _starts(tmp_path, name):
    tree = build_tree([tmp_path])
    program = parse_program(tmp_path / name)
    analyse_program(program, tree)
    return {m.target: m.start for m in program.motions}


# The handler moves the robot away and does not come back: while it is on, no start is known.
_FLEE = "DEF flee( )\nBRAKE\nPTP XAWAY\nRESUME\nEND\n"


def test_an_interrupt_on_in_the_caller_is_on_in_the_routines_it_calls(tmp_path):
    # KRL: an interrupt is valid at the level that declares it and in every routine called below
    (tmp_path / "main.src").write_text("DEF main( )\nINTERRUPT DECL 5 WHEN $IN[5] DO flee( )\n"
                                       "PTP XP1\nINTERRUPT ON 5\nwork( )\nEND\n" + _FLEE)
    (tmp_path / "work.src").write_text("DEF work( )\nPTP XP2\nPTP XP3\nEND\n")
    starts = _starts(tmp_path, "work.src")
    for target in ("XP2", "XP3"):
        assert not starts[target].known
        assert "interrupt 5" in starts[target].reason and "line 4 of main()" in starts[target].reason


def test_a_callee_switching_the_interrupt_off_gets_its_starts_back(tmp_path):
    (tmp_path / "main.src").write_text("DEF main( )\nINTERRUPT DECL 5 WHEN $IN[5] DO flee( )\n"
                                       "PTP XP1\nINTERRUPT ON 5\nwork( )\nEND\n" + _FLEE)
    (tmp_path / "work.src").write_text("DEF work( )\nPTP XP2\nINTERRUPT OFF 5\nPTP XP3\nPTP XP4\nEND\n")
    starts = _starts(tmp_path, "work.src")
    assert not starts["XP2"].known  # it starts while the interrupt is on
    assert starts["XP3"].known and starts["XP3"].point == "XP2"  # off before it starts
    assert starts["XP4"].known and starts["XP4"].point == "XP3"


def test_an_interrupt_switched_on_in_a_callee_stays_on_after_it_returns(tmp_path):
    # declared in the caller, switched on down in the callee: on for the caller's next moves
    (tmp_path / "main.src").write_text("DEF main( )\nINTERRUPT DECL 5 WHEN $IN[5] DO flee( )\n"
                                       "PTP XP1\narm( )\nPTP XP2\nPTP XP3\nEND\n" + _FLEE)
    (tmp_path / "arm.src").write_text("DEF arm( )\nINTERRUPT ON 5\nEND\n")
    starts = _starts(tmp_path, "main.src")
    assert not starts["XP2"].known and "line 2 of arm()" in starts["XP2"].reason
    assert not starts["XP3"].known


def test_an_interrupt_declared_only_in_the_callee_ends_with_it(tmp_path):
    # not GLOBAL and declared down in the callee: the caller's level does not know it
    (tmp_path / "main.src").write_text("DEF main( )\nPTP XP1\nlocal( )\nPTP XP2\nEND\n")
    (tmp_path / "local.src").write_text("DEF local( )\nINTERRUPT DECL 6 WHEN $IN[6] DO flee( )\n"
                                        "INTERRUPT ON 6\nPTP XP5\nEND\n" + _FLEE)
    starts = _starts(tmp_path, "main.src")
    assert starts["XP2"].known and starts["XP2"].point == "XP5"
    assert not _starts(tmp_path, "local.src")["XP5"].known


def test_a_non_moving_handler_leaves_the_callees_alone(tmp_path):
    (tmp_path / "main.src").write_text("DEF main( )\nINTERRUPT DECL 5 WHEN $IN[5] DO note( )\n"
                                       "PTP XP1\nINTERRUPT ON 5\nwork( )\nEND\n"
                                       "DEF note( )\n$OUT[3] = TRUE\nEND\n")
    (tmp_path / "work.src").write_text("DEF work( )\nPTP XP2\nPTP XP3\nEND\n")
    starts = _starts(tmp_path, "work.src")
    assert starts["XP2"].known and starts["XP2"].point == "XP1"
    assert starts["XP3"].known and starts["XP3"].point == "XP2"


def test_scan_and_optimize_see_an_interrupt_declared_in_another_file_alike(tmp_path):
    # declared (not GLOBAL) in main.src, switched on in arm.src: build_tree analyses arm.src with
    # the whole tree, analyse_program (what each optimize job runs) with its one module
    (tmp_path / "main.src").write_text("DEF main( )\nINTERRUPT DECL 5 WHEN $IN[5] DO flee( )\n"
                                       "arm( )\nEND\n" + _FLEE)
    (tmp_path / "arm.src").write_text("DEF arm( )\nPTP XP1\nINTERRUPT ON 5\nPTP XP2\nEND\n")
    tree = build_tree([tmp_path], programs=[scanned := parse_program(tmp_path / "arm.src")])
    job = parse_program(tmp_path / "arm.src")
    analyse_program(job, tree)
    for program in (scanned, job):
        xp2 = program.motions[1].start
        assert not xp2.known and "flee()" in xp2.reason


def test_an_interrupt_declared_nowhere_is_not_taken_as_harmless(tmp_path):
    (tmp_path / "go.src").write_text("DEF go( )\nPTP XP1\nINTERRUPT ON 9\nPTP XP2\nEND\n")
    xp2 = _starts(tmp_path, "go.src")["XP2"]
    assert not xp2.known and "no INTERRUPT DECL 9" in xp2.reason


def test_a_routine_called_from_a_file_that_does_not_parse_is_entered_from_an_unknown_place(tmp_path):
    # work() is called after XHOME in cellA and after XP5 in cellB; cellB does not parse
    (tmp_path / "cella.src").write_text("DEF cellA( )\nPTP XHOME\nwork( )\nEND\n")
    (tmp_path / "cellb.src").write_text("DEF cellB( )\nPTP XP5\nwork( )\nIF THEN ENDWHILE\nEND\n")
    (tmp_path / "work.src").write_text("DEF work( )\nPTP XP1\nEND\n")
    (tmp_path / "other.src").write_text("DEF other( )\nPTP XHOME\nside( )\nEND\n")
    (tmp_path / "side.src").write_text("DEF side( )\nPTP XP2\nEND\n")
    tree = build_tree([tmp_path])
    work = parse_program(tmp_path / "work.src")
    analyse_program(work, tree)
    info = work.motions[0].start
    assert not info.known, info  # was: known, XHOME (cellB's call never reached the join)
    assert "cellb.src, which does not parse (line 5: " in info.reason  # the parser stops at line 5
    side = parse_program(tmp_path / "side.src")  # cellB does not name side(): it is not affected
    analyse_program(side, tree)
    assert side.motions[0].start.known and side.motions[0].start.point == "XHOME"


def test_a_call_of_a_routine_whose_file_does_not_parse_says_so(tmp_path):
    (tmp_path / "main.src").write_text("DEF main( )\nPTP XHOME\ngrip( )\nPTP XP1\nEND\n")
    (tmp_path / "grip.src").write_text("DEF grip( )\nIF THEN ENDWHILE\nEND\n")
    tree = build_tree([tmp_path])
    main = parse_program(tmp_path / "main.src")
    analyse_program(main, tree)
    info = main.motions[1].start
    assert not info.known and "grip.src defines it but does not parse" in info.reason
