"""Moves to where the robot is (``PTP $AXIS_ACT``, ``LIN $POS_ACT``) and variables assigned the
robot's current position (``xStart = $AXIS_ACT``): the robot stays where it was, so what follows
starts where the position before came from, a routine's entry included, and the [[start]] entry
of that routine lifts them. Each expectation is read off the program text by hand."""

from krlopt.commands.scan import scan_paths
from krlopt.krl.causes import Kind
from krlopt.krl.flow import analyse_program
from krlopt.krl.parse import parse_program, parse_src
from krlopt.krl.tree import build_tree

DAT = ("DEFDAT MAIN\nDECL E6AXIS XP1={A1 0,A2 -90,A3 90,A4 0,A5 10,A6 0}\n"
       "DECL E6AXIS XP2={A1 10,A2 -80,A3 95,A4 0,A5 20,A6 0}\n"
       "DECL E6AXIS XP3={A1 40,A2 -70,A3 100,A4 0,A5 15,A6 0}\nENDDAT\n")


def _starts(tmp_path, text: str):
    path = tmp_path / "prog.src"
    path.write_text(text)
    program = parse_src(path)
    return {m.line: m for m in program.motions}


def _tree_moves(root, text: str, hints: str | None = None):
    root.mkdir(parents=True, exist_ok=True)
    (root / "main.src").write_text(text)
    (root / "main.dat").write_text(DAT)
    if hints is not None:
        (root / "krlopt.toml").write_text(hints)
    program = parse_program(root / "main.src")
    analyse_program(program, build_tree([root]))
    return {m.line: m for m in program.motions}


def test_a_move_to_the_current_position_stays_where_the_robot_is(tmp_path):
    m = _starts(tmp_path, "DEF prog( )\nPTP XP1\nPTP $AXIS_ACT\nPTP XP2\nLIN $POS_ACT\nPTP XP3\nEND\n")
    assert m[3].start.known and m[3].start.point == "XP1"
    assert m[4].start.known and m[4].start.point == "XP1" and m[4].start.line == 2
    assert m[6].start.known and m[6].start.point == "XP2"


def test_a_variable_assigned_the_current_position_holds_the_point_the_robot_was_at(tmp_path):
    m = _starts(tmp_path, "DEF prog( )\nPTP XP1\nxBack = $AXIS_ACT\nPTP XP2\nPTP xBack\nPTP XP3\nEND\n")
    assert m[5].start.known and m[5].start.point == "XP2"
    assert m[5].target_value.kind == "point" and m[5].target_value.key == "XP1"  # its end: back at XP1
    assert m[6].start.known and m[6].start.point == "XP1"  # after PTP xBack the robot is at XP1


def test_measured_and_cartesian_current_positions_count_too(tmp_path):
    m = _starts(tmp_path, "DEF prog( )\nPTP XP1\nxA = $AXIS_ACT_MEAS\nxB = $POS_ACT\nPTP XP2\n"
                "PTP xA\nPTP XP3\nLIN xB\nPTP XP2\nEND\n")
    assert m[7].start.point == "XP1" and m[9].start.point == "XP1"


def test_where_the_position_is_the_routine_entry_the_entry_is_the_blocker(tmp_path):
    """Before the fix: "xBack is assigned $AXIS_ACT at line 3: known only on the controller" (no
    entry lifts it). The robot is where prog() was entered, so its [[start]] entry lifts it."""
    text = "DEF main( )\nPTP $AXIS_ACT\nxBack = $AXIS_ACT\nPTP XP2\nPTP xBack\nPTP XP3\nEND\n"
    m = _tree_moves(tmp_path / "plain", text)
    assert not m[4].start.known and "first motion" not in m[4].start.reason
    assert "the robot is where routine main was entered" in m[4].start.reason
    assert [c.kind for c in m[4].start.causes] == [Kind.ENTRY]
    assert not m[6].start.known and [c.root().kind for c in m[6].start.causes] == [Kind.ENTRY]
    hinted = _tree_moves(tmp_path / "hinted", text, '[[start]]\nroutine = "main"\npoint = "XP1"\n')
    assert hinted[4].start.known and hinted[4].start.point == "XP1"
    assert hinted[5].start.point == "XP2"
    assert hinted[5].target_value.key == "XP1"  # PTP xBack goes back to where main was entered
    assert hinted[6].start.known and hinted[6].start.point == "XP1"


def test_a_current_position_behind_a_call_without_source_names_the_call(tmp_path):
    text = "DEF main( )\nPTP XP1\nGripper( )\nxBack = $AXIS_ACT\nPTP XP2\nPTP xBack\nPTP XP3\nEND\n"
    m = _tree_moves(tmp_path / "plain", text)
    roots = [c.root() for c in m[7].start.causes]
    assert [(r.kind, r.subject) for r in roots] == [(Kind.NO_SOURCE, "Gripper")]
    assert "XBACK is assigned $AXIS_ACT at line 4, where the robot's position is not known" in (
        m[7].start.reason)
    lifted = _tree_moves(tmp_path / "hinted", text, '[[call]]\nname = "Gripper"\nmoves = false\n')
    assert lifted[7].start.known and lifted[7].start.point == "XP1"


def test_a_current_position_where_paths_disagree_stays_unknown(tmp_path):
    m = _starts(tmp_path, "DEF prog( )\nIF $IN[1] THEN\nPTP XP1\nELSE\nPTP XP2\nENDIF\nxBack = $AXIS_ACT\n"
                "PTP XP3\nPTP xBack\nPTP XP1\nEND\n")
    assert m[9].start.known and m[9].start.point == "XP3"
    assert not m[10].start.known and "leave the robot at different points" in m[10].start.reason


def test_a_routine_ending_at_an_axis_literal_is_proposed_as_its_start(tmp_path):
    """A program run in a cycle starts where it ends: the proposal gives the axis literal it
    ends at as ``axes`` (before: a literal end proposed nothing)."""
    root = tmp_path / "cell"
    root.mkdir()
    (root / "cycle.src").write_text("DEF cycle( )\nPTP {A1 0,A2 -90,A3 90,A4 0,A5 45,A6 0}\n"
                                    "PTP {A1 20,A2 -80,A3 90,A4 0,A5 45,A6 0}\n"
                                    "PTP {A1 0,A2 -90,A3 90,A4 0,A5 45,A6 0}\nEND\n")
    doc = scan_paths([root], all_ptp=True, blockers=True)
    entry = next(b for b in doc["blockers"] if "cycle() is entered" in b["cause"])
    assert entry["hint"] == '[[start]]\nroutine = "cycle"\naxes = "{A1 0,A2 -90,A3 90,A4 0,A5 45,A6 0}"\n'
    (root / "krlopt.toml").write_text(entry["hint"])
    after = scan_paths([root], all_ptp=True)
    first = after["programs"][0]["motions"][0]
    assert first["start_known"] and first["end_known"]


def test_corpus_bco_moves_wait_on_the_entry(corpus_dir):
    """ros_rsi (KR C2): PTP $AXIS_ACT, then PTP HOME: HOME starts where ros_rsi() is entered (no
    point of the program says where; no entry is proposed). RSI_AxisCorr (KR C4) ends at the
    axis literal it starts with: that is proposed, and lifts its first move."""
    repo = corpus_dir / "ros-industrial__kuka_experimental"
    doc = scan_paths([repo], all_ptp=True, blockers=True)
    rows = {(p["src"].rsplit("__", 1)[-1], m["line"]): m for p in doc["programs"] if p["src"]
            for m in p["motions"]}
    c2 = [p for p in doc["programs"] if p["src"] and "KR_C2" in p["src"]][0]
    home = next(m for m in c2["motions"] if m["line"] == 106)
    assert not home["start_known"] and "the robot is where routine ros_rsi was entered" in home["reason"]
    assert rows[("ros_rsi.src", 69)]["reason"].startswith("first motion of routine RSI_AxisCorr")
    hint = next(b["hint"] for b in doc["blockers"] if "RSI_AxisCorr() is entered" in b["cause"])
    assert 'axes = "{A1 0,A2 -90,A3 90,A4 0,A5 90,A6 0}"' in hint


def test_a_routine_ending_after_a_relative_move_proposes_no_point(tmp_path):
    """It ends at XP1 moved by {A1 10}, not at XP1: no [[start]] point is proposed from it."""
    root = tmp_path / "cell"
    root.mkdir()
    (root / "cycle.src").write_text("DEF cycle( )\nPTP XP1\nPTP_REL {A1 10}\nEND\n")
    (root / "cycle.dat").write_text(DAT.replace("MAIN", "CYCLE"))
    doc = scan_paths([root], all_ptp=True, blockers=True)
    entry = next(b for b in doc["blockers"] if "cycle() is entered" in b["cause"])
    assert entry["hint"] is None
