"""The project file krlopt.toml (krlopt/krl/hints.py): its facts reach the analysis and are
named in the reasons; every kind of bad entry is an error naming the file and line; a run
without a project file is unchanged."""

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.jointspace import vel_percent
from krlopt.krl.flow import analyse_program
from krlopt.krl.hints import HintsError, load_hints
from krlopt.krl.parse import parse_program
from krlopt.krl.tree import build_tree

MAIN = ("DEF main( )\nINTERRUPT DECL 5 WHEN $IN[1] DO A10( )\nwork( )\nINTERRUPT ON 5\nPTP XP1\nPTP XP2\n"
        "INTERRUPT OFF 5\nGripper( )\nPTP XP3\nSetVel( )\nPTP XP1\nEND\n")
DAT = ("DEFDAT MAIN\nDECL E6AXIS XP1={A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\n"
       "DECL E6AXIS XP2={A1 10,A2 -80,A3 95,A4 0,A5 20,A6 0}\n"
       "DECL E6AXIS XP3={A1 40,A2 -70,A3 100,A4 0,A5 15,A6 0}\n"
       "DECL GLOBAL E6AXIS XHOME={A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\nENDDAT\n")
WORK = "DEF work( )\nPTP XHOME\nEND\n"
GOOD = ('[[start]]\nroutine = "main"\npoint = "XHOME"\n\n'
        '[[interrupt]]\nnumber = 5\nroutine = "A10"\nmoves = false\n\n'
        '[[call]]\nname = "Gripper"\nmoves = false\n\n'
        '[[speed]]\nroutine = "SetVel"\nvel_percent = 30\n')


def _backup(tmp_path, hints: str | None = None):
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "main.src").write_text(MAIN)
    (tmp_path / "main.dat").write_text(DAT)
    (tmp_path / "work.src").write_text(WORK)
    if hints is not None:
        (tmp_path / "krlopt.toml").write_text(hints)
    return tmp_path


def _moves(tmp_path, name="main.src"):
    tree = build_tree([tmp_path])
    program = parse_program(tmp_path / name)
    analyse_program(program, tree)
    return program, {m.line: m for m in program.motions}


def test_without_a_project_file_the_moves_stay_unknown(tmp_path):
    _, m = _moves(_backup(tmp_path))
    assert not m[6].start.known and "A10()" in m[6].start.reason  # interrupt 5's handler has no source
    assert not m[9].start.known and "Gripper()" in m[9].start.reason
    assert not m[11].speed.known and "SetVel()" in m[11].speed.reason
    _, w = _moves(tmp_path, "work.src")
    assert not w[2].start.known


def test_the_facts_lift_the_causes_and_are_named_in_the_reasons(tmp_path):
    program, m = _moves(_backup(tmp_path, GOOD))
    assert m[6].start.known and m[6].start.point == "XP1"  # interrupt 5 does not move: XP1 holds
    assert m[9].start.known and m[9].start.point == "XP2"
    assert "krlopt.toml:10: Gripper() does not move" in m[9].start.reason
    assert vel_percent(program, m[11]) == 30.0
    assert "krlopt.toml:14: SetVel() sets VEL 30 %" in m[11].speed.reason
    _, w = _moves(tmp_path, "work.src")  # main starts at XHOME and calls work() before any motion
    assert w[2].start.known and w[2].start.point == "XHOME"
    assert "krlopt.toml:1: main starts at XHOME" in w[2].start.reason


def test_a_call_that_ends_at_a_point(tmp_path):
    hints = '[[call]]\nname = "Gripper"\nmoves = true\nends = "XP1"\n'
    _, m = _moves(_backup(tmp_path, hints))
    assert m[9].start.known and m[9].start.point == "XP1" and "Gripper() ends at XP1" in m[9].start.reason


def test_move_entries_select_a_move_with_its_options(tmp_path):
    hints = '[[move]]\nfile = "main.src"\nline = 9\nslack = 0.2\n'
    _, m = _moves(_backup(tmp_path, hints))
    assert m[9].flag is not None and m[9].flag.options["slack"] == "0.2"


def test_scan_takes_hints_from_a_file_and_from_the_root(tmp_path):
    root = _backup(tmp_path / "b")
    (tmp_path / "facts.toml").write_text(GOOD)
    facts = str(tmp_path / "facts.toml")
    given = json.loads(CliRunner().invoke(cli, ["scan", str(root), "--all-ptp", "--format", "json",
                                                "--no-blockers", "--hints", facts]).output)
    (root / "krlopt.toml").write_text(GOOD)
    found = json.loads(CliRunner().invoke(cli, ["scan", str(root), "--all-ptp", "--format", "json",
                                                "--no-blockers"]).output)
    for doc in (given, found):
        rows = {m["line"]: m for p in doc["programs"] if p["name"] == "main" for m in p["motions"]}
        assert rows[9]["start_known"] and rows[11]["speed_known"] and rows[11]["vel_percent"] == 30.0


@pytest.mark.parametrize("text, line, words", [
    ('[[call]]\nname = "Gripper"\nmoves = false\ncolour = "red"\n', 4, "unknown key 'colour'"),
    ('[[calls]]\nname = "Gripper"\n', 1, "unknown entry [[calls]]"),
    ('[[call]]\nname = "Gripper"\n', 1, "needs 'moves'"),
    ('[[call]]\nname = "Gripper"\nmoves = "no"\n', 3, "must be true or false"),
    ('[[speed]]\nroutine = "SetVel"\nvel_percent = 250\n', 3, "must be a number > 0"),
    ('[[call]]\nname = "Gripper"\nmoves = false\nends = "XP1"\n', 4, "contradicts ends"),
    ('[[call]]\nname = "Gripper"\nmoves = true\n', 3, "needs ends"),
    ('[[start]]\nroutine = "main"\npoint = "XP1"\naxes = "{A1 0,A2 0,A3 0,A4 0,A5 0,A6 0}"\n', 1,
     "give point or axes"),
    ('[[start]]\nroutine = "main"\naxes = "{A1 0}"\n', 3, "must give A1 to A6"),
    ('[[call]]\nname = "Gripper"\nmoves = false\n\n[[call]]\nname = "Gripper"\nmoves = true\nends = "XP1"\n',
     5, "contradicts the entry at line 1"),
    ('[[call]\nname = 1\n', 1, "not valid TOML"),
    ('[[start]]\nroutine = "nowhere"\npoint = "XP1"\n', 1, "no routine of that name"),
    ('[[start]]\nroutine = "main"\npoint = "XNOWHERE"\n', 1, "is not a point declared in the tree"),
    ('\n[[call]]\nname = "NeverCalled"\nmoves = false\n', 2, "no routine of that name is called"),
    ('[[interrupt]]\nnumber = 7\nmoves = false\n', 1, "no INTERRUPT DECL 7"),
    ('[[interrupt]]\nnumber = 5\nroutine = "B20"\nmoves = false\n', 1,
     "its handler in the tree is not B20()"),
    ('[[move]]\nfile = "main.src"\nline = 4\n', 1, "no motion at that line"),
    ('[[move]]\nfile = "other.src"\nline = 5\n', 1, "no .src of the tree ends with it"),
])
def test_bad_project_files_are_errors_naming_file_and_line(tmp_path, text, line, words):
    root = _backup(tmp_path, text)
    with pytest.raises(HintsError) as err:
        build_tree([root])
    assert str(err.value).startswith(f"{root / 'krlopt.toml'}:{line}:"), str(err.value)
    assert words in str(err.value)
    result = CliRunner().invoke(cli, ["scan", str(root), "--no-blockers"])
    assert result.exit_code == 2 and f"krlopt.toml:{line}:" in result.output and words in result.output


def test_several_problems_are_all_named(tmp_path):
    path = tmp_path / "krlopt.toml"
    path.write_text('[[call]]\nname = "a"\nmoves = 1\n\n[[speed]]\nroutine = "b"\nvel_percent = 0\n')
    with pytest.raises(HintsError) as err:
        load_hints(path)
    assert len(err.value.problems) == 2 and [p[1] for p in err.value.problems] == [3, 7]


def test_optimize_takes_the_facts_from_hints_and_from_the_root(tmp_path):
    root = tmp_path / "b"
    root.mkdir()
    (root / "prog.src").write_text("DEF prog( )\nPTP XP1\nPTP XP2\nEND\n")
    (root / "prog.dat").write_text(DAT.replace("DEFDAT MAIN", "DEFDAT PROG"))
    (tmp_path / "facts.toml").write_text('[[start]]\nroutine = "prog"\npoint = "XP3"\n')

    def first(*extra):
        out = CliRunner().invoke(cli, ["optimize", str(root), "--all-ptp", "--dry-run", "--format", "json",
                                       "--no-progress", *extra])
        return next(m for m in json.loads(out.output)["moves"] if m["line"] == 2)

    assert first()["reason"].startswith("start not known (first motion of routine prog)")
    assert not first("--hints", str(tmp_path / "facts.toml"))["reason"].startswith("start not known")
    (root / "krlopt.toml").write_text('[[start]]\nroutine = "prog"\npoint = "XP3"\n')
    assert not first()["reason"].startswith("start not known")


def _prog_backup(root, hints: str | None = None, flag: str = ""):
    root.mkdir(parents=True, exist_ok=True)
    (root / "prog.src").write_text(f"DEF prog( )\nPTP XP1\n{flag}PTP XP2\nEND\n")
    (root / "prog.dat").write_text(DAT.replace("DEFDAT MAIN", "DEFDAT PROG"))
    if hints is not None:
        (root / "krlopt.toml").write_text(hints)
    return root


def test_move_options_precedence_flag_then_move_entry_then_command_line_then_defaults(tmp_path):
    from krlopt.krl.hints import move_option

    facts = ('[[defaults]]\nslack = 0.1\nmax_deviation = 40\n\n'
             '[[move]]\nfile = "prog.src"\nline = {line}\nslack = 0.3\n')
    root = _prog_backup(tmp_path / "a", facts.format(line=4), ";@krlopt slack=0.5\n")
    tree = build_tree([root])
    program = parse_program(root / "prog.src")
    analyse_program(program, tree)
    m = {x.line: x for x in program.motions}
    hints = tree.flow.hints
    assert move_option(m[4], "slack", hints, 0.2, True) == ("0.5", None)  # the program's flag wins
    assert move_option(m[4], "max_deviation", hints, None, False) == ("40", "krlopt.toml:3")
    assert move_option(m[2], "slack", hints, 0.0, False) == ("0.1", "krlopt.toml:2")  # [[defaults]]
    assert move_option(m[2], "slack", hints, 0.2, True) == (0.2, None)  # --slack given beats [[defaults]]
    assert move_option(m[2], "slack", None, 0.0, False) == (0.0, None)  # no project file
    root = _prog_backup(tmp_path / "b", facts.format(line=3))
    tree = build_tree([root])
    program = parse_program(root / "prog.src")
    analyse_program(program, tree)
    m = {x.line: x for x in program.motions}
    # no flag: the [[move]] entry (its header at line 5) beats --slack and [[defaults]]
    assert move_option(m[3], "slack", tree.flow.hints, 0.2, True) == ("0.3", "krlopt.toml:5")


def test_defaults_repeated_with_another_value_are_an_error(tmp_path):
    root = _prog_backup(tmp_path / "a", "[[defaults]]\nslack = 0.1\n\n[[defaults]]\nslack = 0.2\n")
    with pytest.raises(HintsError) as err:
        build_tree([root])
    assert str(err.value).startswith(f"{root / 'krlopt.toml'}:5:")
    assert "contradicts slack = 0.1" in str(err.value)


def test_optimize_applies_the_defaults_and_names_them_in_the_notes(tmp_path):
    facts = '[[start]]\nroutine = "prog"\npoint = "XP3"\n\n[[defaults]]\nslack = 0.1\n'
    root = _prog_backup(tmp_path / "b", facts)

    def move(*extra):
        out = CliRunner().invoke(cli, ["optimize", str(root), "--all-ptp", "--dry-run", "--format", "json",
                                       "--no-progress", "--jobs", "1", *extra])
        return next(m for m in json.loads(out.output)["moves"] if m["line"] == 2)

    assert "slack 0.1 s (krlopt.toml:6)" in move()["notes"]
    assert not any(n.startswith("slack") for n in move("--slack", "0")["notes"])  # the command line wins


def test_measure_takes_the_facts_from_hints_and_from_the_root(tmp_path):
    from tests.measure import synthetic

    def axis(a):
        return "{" + ",".join(f"A{i} {v}" for i, v in enumerate(a, start=1)) + "}"

    xp2, xhome = tuple(synthetic.PLAN[0][0]), tuple(synthetic.PLAN[1][0])  # the recording's move 2
    root = tmp_path / "b"
    root.mkdir()
    (root / "main.src").write_text("DEF main( )\n  PTP XP1\n  Sub( )\n  PTP XHOME\nEND\n")
    (root / "main.dat").write_text(f"DEFDAT MAIN\nDECL E6AXIS XP1={axis((0, -90, 90, 0, 0, 0))}\n"
                                   f"DECL E6AXIS XP2={axis(xp2)}\nENDDAT\n")
    (root / "$config.dat").write_text(f"DEFDAT $CONFIG\nDECL E6AXIS XHOME={axis(xhome)}\nENDDAT\n")
    log = tmp_path / "trace.csv"
    synthetic.write_csv(log, *synthetic.recording())
    facts = tmp_path / "facts.toml"
    facts.write_text('[[call]]\nname = "Sub"\nmoves = true\nends = "XP2"\n')

    def measure(*extra):
        return CliRunner().invoke(cli, ["measure", str(log), "--program", str(root / "main.src"),
                                        "--line", "4", "--format", "json", *extra])

    without = measure()
    assert without.exit_code != 0 and "start not known" in without.output and "Sub()" in without.output
    for result in (measure("--hints", str(facts)),
                   (root.joinpath("krlopt.toml").write_text(facts.read_text()
                                                            + '\n[[move]]\nfile = "main.src"\nline = 3\n'),
                    measure())[1]):  # the root's file; its [[move]] lines are not measure's business
        assert result.exit_code == 0, result.output
        assert json.loads(result.stdout)["compare"]["start_deg"] == pytest.approx(xp2)


def test_review_takes_the_facts_of_the_optimised_input(tmp_path):
    facts = '[[start]]\nroutine = "prog"\npoint = "XP3"\n'
    root = _prog_backup(tmp_path / "b", facts + '\n[[move]]\nfile = "prog.src"\nline = 2\n')
    out = tmp_path / "out"
    # --nominal: this tests which facts the review takes; the robust default finds no via here
    done = CliRunner().invoke(cli, ["optimize", str(root), "-o", str(out), "--no-progress", "--jobs", "1",
                                    "--format", "json", "--nominal"])
    assert done.exit_code == 0, done.output
    assert [m["status"] for m in json.loads(done.output)["moves"] if m["line"] == 2] == ["optimized"]
    page = tmp_path / "review.html"
    # OUT holds the copied krlopt.toml whose [[move]] line 2 is now the via: the review takes ORIG's
    # file without its [[move]] entries
    result = CliRunner().invoke(cli, ["review", str(root), str(out), "-o", str(page), "--tradeoff", "",
                                      "--nominal"])
    assert result.exit_code == 0, result.output
    assert "1 via point(s)" in result.output
    (root / "krlopt.toml").unlink()
    (out / "krlopt.toml").unlink()
    (tmp_path / "facts.toml").write_text(facts)
    result = CliRunner().invoke(cli, ["review", str(root), str(out), "-o", str(page), "--tradeoff", "",
                                      "--nominal"])
    assert "0 via point(s)" in result.output  # without the facts the via's start is not known
    result = CliRunner().invoke(cli, ["review", str(root), str(out), "-o", str(page), "--tradeoff", "",
                                      "--nominal", "--hints", str(tmp_path / "facts.toml")])
    assert result.exit_code == 0 and "1 via point(s)" in result.output, result.output
