"""Issue 9 through the CLI: every broken input fails loudly and locally, the batch goes on.

One batch holds a good program (the thesis move, hand-written) and one broken program per case.
Each case must be named with file and line (and column where there is one) in the JSON document,
the ``--report`` CSV and the table run; its files are copied unchanged; the good program is
written and re-parses; the input tree is never touched; the exit code is 1.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.krl import parse_program
from tests.conftest import SAMPLES, tree_hash

from .programs import END, GOOD_DECLS, START, dat, point, src, write_program

XHOME = GOOD_DECLS[0]


def _p1(value: str, type_name: str = "E6AXIS") -> list[str]:
    return [XHOME, point("XP1", value, type_name)]


# name -> (.src text or bytes or None, .dat text or bytes or None)
PROGRAMS = {
    "Good": (src("Good"), dat("Good", GOOD_DECLS)),
    "Trunc": (src("Trunc")[:-12], dat("Trunc", GOOD_DECLS)),
    "TruncDat": (src("TruncDat"), dat("TruncDat", GOOD_DECLS)[:120]),
    "Binary": (b"DEF Binary( )\n\x00\x01\x02\x03\nEND\n", dat("Binary", GOOD_DECLS)),
    "Utf16": (src("Utf16").encode("utf-16"), dat("Utf16", GOOD_DECLS)),
    "NoDat": (src("NoDat"), None),
    "LitNoDat": (src("LitNoDat", before=START, target=END), None),
    "Undef": (src("Undef", target="XP3"), dat("Undef", GOOD_DECLS)),
    "Dup": (src("Dup"), dat("Dup", GOOD_DECLS + [point("XP1", START)])),
    "Missing": (src("Missing"), dat("Missing", _p1("{A1 -7.61,A2 -119.27,A4 10.27,A5 32.41,A6 -10.19}"))),
    "Inf": (src("Inf"), dat("Inf", _p1("{A1 1e400,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"))),
    "Nan": (src("Nan"), dat("Nan", _p1("{A1 nan,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"))),
    "Absurd": (src("Absurd"), dat("Absurd", _p1("{A1 1e9,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"))),
    "Range": (src("Range"), dat("Range", _p1("{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 150,A6 -10.19}"))),
    "Unreach": (src("Unreach"), dat("Unreach", _p1("{X 9000,Y 0,Z 1500,A 0,B 90,C 0,S 2,T 35}", "E6POS"))),
    "NoTool": (src("NoTool"), dat("NoTool", _p1("{X 1500,Y 0,Z 1500,A 0,B 90,C 0,S 2,T 35}", "E6POS")
                                  + ["DECL FDAT FP1={TOOL_NO 3,BASE_NO 0,IPO_FRAME #BASE}"])),
    "BadKey": (src("BadKey", flag="durtion=1.2"), dat("BadKey", GOOD_DECLS)),
    "BadVal": (src("BadVal", flag="duration=-1"), dat("BadVal", GOOD_DECLS)),
    "OnlyDat": (None, dat("OnlyDat", GOOD_DECLS)),
}

# name -> (file the error names, line, column or None, words the message must hold)
# Lines follow from how programs.py lays the programs out: .src line 3 is the flag, line 4
# the flagged PTP; .dat line 2 is XHOME, line 3 XP1, line 4 a second XP1.
EXPECTED = {
    "Trunc": ("Trunc.src", 3, None, ["end of KRL source", "truncated"]),
    "TruncDat": ("TruncDat.dat", 2, None, ["truncated"]),
    "Binary": ("Binary.src", 2, None, ["binary file"]),
    "Utf16": ("Utf16.src", 1, None, ["UTF-16", "UTF-8"]),
    "NoDat": ("NoDat.src", 4, 1, ["XHOME is not declared", "put NoDat.dat next to it"]),
    "LitNoDat": ("LitNoDat.src", 4, 1, ["not written", "no .dat"]),
    "Undef": ("Undef.src", 4, 1, ["XP3 is not declared", "declare XP3 in Undef.dat"]),
    "Dup": ("Dup.dat", 4, 1, ["XP1 is declared 2 times", "lines 3, 4", "keep one"]),
    "Missing": ("Missing.dat", 3, 1, ["axis A3 is missing"]),
    "Inf": ("Inf.dat", 3, 1, ["A1 = inf", "not a usable number"]),
    "Nan": ("Nan.dat", 3, 21, ["unexpected 'nan'"]),
    "Absurd": ("Absurd.dat", 3, 1, ["A1 = 1000000000.0", "not a usable number"]),
    "Range": ("Range.dat", 3, 1, ["A5 150.000 outside [-125, 125]", "re-teach"]),
    "Unreach": ("Unreach.dat", 3, 1, ["out of reach"]),
    "NoTool": ("NoTool.dat", 3, 1, ["TOOL_DATA[3]", "give --config"]),
    "BadKey": ("BadKey.src", 3, 10, ["unknown ;@krlopt key 'durtion'"]),  # the column of the key
    "BadVal": ("BadVal.src", 3, 10, ["duration must be a number from"]),
}


def _where(name: str) -> str:
    file, line, column, _ = EXPECTED[name]
    return f"{file}:{line}" + (f":{column}" if column else "")


def build_tree(root: Path) -> Path:
    root.mkdir(parents=True)
    for name, (s, d) in PROGRAMS.items():
        write_program(root, name, s, d)
    (root / "notes.txt").write_text("not KRL, copied as it is\n")
    (root / "cell").mkdir()
    write_program(root / "cell", "Good2", src("Good2"), dat("Good2", GOOD_DECLS))
    os.symlink("/etc/hostname", root / "outside.src")
    os.symlink("/etc", root / "etc_link")
    return root


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    base = tmp_path_factory.mktemp("batch")
    inp = build_tree(base / "in")
    before = tree_hash(inp)
    runs = {}
    for fmt in ("json", "table"):
        out, report = base / f"out_{fmt}", base / f"report_{fmt}.csv"
        result = invoke("optimize", inp, "-o", out, "--report", report, "--format", fmt, "--jobs", 1,
                        "--no-progress")
        rows = list(csv.DictReader(io.StringIO(report.read_bytes().decode("utf-8-sig"))))
        runs[fmt] = (result, out, rows)
    return inp, before, runs


def test_exit_code_1_and_input_tree_unchanged(batch):
    inp, before, runs = batch
    for result, _, _ in runs.values():
        assert result.exit_code == 1, result.output
    assert tree_hash(inp) == before


def _json_failure(doc: dict, name: str) -> str:
    texts = [f"{m['reason']}" for m in doc["moves"] if m["program"] == name and m["status"] == "failed"]
    texts += [f"{e['file']}:{e['line']}" + (f":{e['column']}" if e["column"] else "") + f": {e['message']}"
              for e in doc["errors"] if Path(e["file"]).stem == name]
    assert texts, f"{name} is not listed as failed in the JSON document"
    return "\n".join(texts)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_failure_named_with_file_and_line_in_every_format(batch, name):
    _, _, runs = batch
    words = EXPECTED[name][3]
    doc = json.loads(runs["json"][0].stdout)
    rows = runs["json"][2]
    csv_text = "\n".join(r["reason"] for r in rows if r["program"] == name and r["status"] == "failed")
    for text in (_json_failure(doc, name), csv_text, runs["table"][0].output):
        assert _where(name) in text, text
        for word in words:
            assert word in text, text


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_failed_program_copied_unchanged(batch, name):
    inp, _, runs = batch
    for _, out, _ in runs.values():
        for path in inp.glob(f"{name}.*"):
            assert (out / path.name).read_bytes() == path.read_bytes(), path.name


def test_good_programs_written_and_reparse(batch):
    inp, _, runs = batch
    doc = json.loads(runs["json"][0].stdout)
    good = {m["program"]: m for m in doc["moves"] if m["status"] == "optimized"}
    assert set(good) == {"Good", "Good2"}
    for _, out, rows in runs.values():
        for rel in ("Good", "cell/Good2"):
            program = parse_program(out / f"{rel}.src", out / f"{rel}.dat")
            targets = [m.target.upper() for m in program.motions]
            assert targets == ["XHOME", "XVIAJUSTOPTUP", "XP1"]
            via = program.dat.find("XViaJustOptUp").value
            assert [via.number(f"A{i}") for i in range(1, 7)] == pytest.approx(
                [good[Path(rel).name]["via"][f"a{i}"] for i in range(1, 7)], abs=1e-9)
        assert {r["program"] for r in rows if r["status"] == "optimized"} == {"Good", "Good2"}


def test_other_files_copied_and_symlinks_not_followed(batch):
    inp, _, runs = batch
    for result, out, _ in runs.values():
        assert (out / "notes.txt").read_bytes() == (inp / "notes.txt").read_bytes()
        assert (out / "OnlyDat.dat").read_bytes() == (inp / "OnlyDat.dat").read_bytes()
        assert not (out / "outside.src").exists() and not (out / "etc_link").exists()
        assert "outside.src: symbolic link, not followed" in result.stderr
        assert "etc_link: symbolic link to a folder, not followed" in result.stderr
    doc = json.loads(runs["json"][0].stdout)
    assert any("outside.src" in w for w in doc["warnings"])


def test_written_vias_within_every_limit(batch):
    """Re-simulate each written via independently from the output files, on the motion it was
    written for (the controller's: the via as PTP C_DIS, then the move)."""
    from krlopt.motion.controller import ControllerMotion
    from krlopt.motion.simulate import simulate_motion
    from krlopt.optimize.executed import MoveSpec
    from krlopt.robot.description import load_robot
    from krlopt.robot.dynamics import build_dynamics

    _, _, runs = batch
    desc, dyn = load_robot(None), build_dynamics(None)
    out = runs["json"][1]
    program = parse_program(out / "Good.src", out / "Good.dat")
    axes = {name: [program.dat.find(name).value.number(f"A{i}") for i in range(1, 7)]
            for name in ("XHOME", "XViaJustOptUp", "XP1")}
    segments = MoveSpec().rewritten(axes["XViaJustOptUp"], axes["XP1"])
    sim = simulate_motion(dyn, ControllerMotion(), axes["XHOME"], segments)
    assert (sim.q >= desc.axis_min_deg).all() and (sim.q <= desc.axis_max_deg).all()
    assert (abs(sim.qd) <= desc.speed_deg_s * (1 + 1e-9)).all()
    assert (abs(sim.tau) <= desc.torque_nm).all()


# ---- batch-level problems: nothing doable, exit 2 --------------------------------------------

@pytest.fixture()
def small(tmp_path):
    inp = tmp_path / "in"
    inp.mkdir()
    write_program(inp, "Good", src("Good"), dat("Good", GOOD_DECLS))
    return inp


def test_empty_folder(tmp_path):
    (tmp_path / "empty").mkdir()
    result = invoke("optimize", tmp_path / "empty", "-o", tmp_path / "out")
    assert result.exit_code == 2
    assert "no files found" in result.stderr and str(tmp_path / "empty") in result.stderr
    assert CliRunner().invoke(cli, ["scan", str(tmp_path / "empty")]).exit_code == 2


def test_missing_input(tmp_path):
    result = invoke("optimize", tmp_path / "nope", "-o", tmp_path / "out")
    assert result.exit_code == 2 and "no such file or folder" in result.stderr and "nope" in result.stderr


@pytest.mark.parametrize("where", ["inside", "symlink"])
def test_output_inside_input_refused(small, where):
    before = tree_hash(small)
    out = small / "out"
    if where == "symlink":
        out = small.parent / "link_out"
        os.symlink(small / "sub", out)
    result = invoke("optimize", small, "-o", out)
    assert result.exit_code == 2
    assert "must not be inside the input" in result.stderr
    assert tree_hash(small) == before and not (small / "out").exists() and not (small / "sub").exists()


def test_report_inside_input_refused(small):
    before = tree_hash(small)
    result = invoke("optimize", small, "-o", small.parent / "out", "--report", small / "r.csv")
    assert result.exit_code == 2 and "--report" in result.stderr
    assert tree_hash(small) == before


def test_output_below_a_file(small):
    blocker = small.parent / "blocker"
    blocker.write_text("x")
    result = invoke("optimize", small, "-o", blocker / "out")
    assert result.exit_code == 2 and "is a file, not a folder" in result.stderr


def test_output_not_writable(small, monkeypatch):
    out = small.parent / "ro"
    out.mkdir()
    if os.geteuid() == 0:  # root may write anywhere: let the permission check see what a user sees
        import krlopt.batch

        real = os.access
        monkeypatch.setattr(krlopt.batch.os, "access",
                            lambda p, mode: False if Path(p) == out else real(p, mode))
    else:
        out.chmod(0o555)
    result = invoke("optimize", small, "-o", out / "sub")
    assert result.exit_code == 2
    assert "not writable" in result.stderr and str(out) in result.stderr
    assert list(out.iterdir()) == []


def test_missing_config(small):
    result = invoke("optimize", small, "-o", small.parent / "out", "--config", small / "nope.dat")
    assert result.exit_code == 2 and "--config" in result.stderr and "nope.dat" in result.stderr


def test_single_broken_file_is_exit_2(tmp_path):
    path = tmp_path / "Bad.src"
    path.write_bytes(b"DEF Bad( )\n\x00\nEND\n")
    result = invoke("optimize", path, "-o", tmp_path / "out", "--format", "json")
    assert result.exit_code == 2
    doc = json.loads(result.stdout)
    assert doc["errors"][0]["file"] == str(path) and doc["errors"][0]["line"] == 2
    assert (tmp_path / "out" / "Bad.src").read_bytes() == path.read_bytes()


# ---- unreadable files and failing writes ----------------------------------------------------

def test_unreadable_files_fail_alone(small, monkeypatch):
    """An unreadable program and an unreadable other file fail; the good program is written."""
    write_program(small, "Unread", src("Unread"), dat("Unread", GOOD_DECLS))
    (small / "secret.txt").write_text("x")
    before = tree_hash(small)
    unreadable = {small / "Unread.src", small / "secret.txt"}
    if os.geteuid() == 0:  # root reads through chmod 000: refuse the read as the OS would a user
        real = Path.read_bytes

        def read_bytes(self):
            if self in unreadable:
                raise PermissionError(13, "Permission denied", str(self))
            return real(self)

        monkeypatch.setattr(Path, "read_bytes", read_bytes)
    else:
        for p in unreadable:
            p.chmod(0)
    out, report = small.parent / "out", small.parent / "r.csv"
    result = invoke("optimize", small, "-o", out, "--report", report, "--format", "json")
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    failed = {Path(e["file"]).name: e["message"] for e in doc["errors"]}
    assert "Permission denied" in failed["Unread.src"] and "cannot read" in failed["Unread.src"]
    assert "not copied" in failed["secret.txt"]
    assert [m["status"] for m in doc["moves"]] == ["optimized"]
    assert b"XViaJustOptUp" in (out / "Good.src").read_bytes()
    assert not (out / "secret.txt").exists() and not (out / "Unread.src").exists()
    assert (out / "Unread.dat").read_bytes() == (small / "Unread.dat").read_bytes()
    rows = list(csv.DictReader(io.StringIO(report.read_bytes().decode("utf-8-sig"))))
    assert {r["file"] for r in rows if r["status"] == "failed"} >= {"Unread.src", "secret.txt"}
    monkeypatch.undo()
    if os.geteuid() != 0:
        for p in unreadable:
            p.chmod(0o644)
    assert tree_hash(small) == before


def test_dat_write_failure_keeps_src_unchanged(small, monkeypatch):
    """When the .dat cannot be written, the .src must not get a via point that needs it."""
    import krlopt.emit.write as write_module

    real = write_module.write_atomic

    def write_atomic(path, data):
        if Path(path).name == "Good.dat":
            raise write_module.OutputError(f"cannot write {path}: No space left on device")
        return real(path, data)

    monkeypatch.setattr(write_module, "write_atomic", write_atomic)
    out = small.parent / "out"
    result = invoke("optimize", small, "-o", out, "--format", "json")
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    assert [m["status"] for m in doc["moves"]] == ["failed"]
    assert "the .dat could not be written" in doc["moves"][0]["reason"]
    assert "No space left on device" in result.stderr
    assert (out / "Good.src").read_bytes() == (small / "Good.src").read_bytes()
    assert not (out / "Good.dat").exists()
    assert [p.name for p in out.iterdir() if p.name.endswith(".tmp")] == []


# ---- scan ------------------------------------------------------------------------------------

def test_scan_lists_errors_data_only_and_symlinks(batch):
    inp, before, _ = batch
    result = CliRunner().invoke(cli, ["scan", str(inp), "--format", "json"])
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    errors = {Path(e["file"]).name: e for e in doc["errors"]}
    for name in ("Trunc", "TruncDat", "Binary", "Utf16", "Nan", "BadKey", "BadVal"):
        file, line, column, _ = EXPECTED[name]
        assert errors[file]["line"] == line, name
        if column:
            assert errors[file]["column"] == column, name
    only = [p for p in doc["programs"] if p["name"] == "OnlyDat"]
    assert only and only[0]["src"] is None and only[0]["data_only"] is True
    assert "outside.src: symbolic link, not followed" in result.stderr
    table = CliRunner().invoke(cli, ["scan", str(inp)])
    assert "data only" in table.stdout and table.exit_code == 1
    assert tree_hash(inp) == before


def test_report_onto_an_input_file_is_refused(tmp_path):
    """Given a program file (not its folder), --report must still not overwrite its partner."""
    work = tmp_path / "cell"
    shutil.copytree(SAMPLES / "kleben_seitenwand", work)
    before = tree_hash(work)
    result = CliRunner().invoke(cli, ["optimize", str(work / "KlebenSeitenwand.src"), "--dry-run",
                                      "--report", str(work / "KlebenSeitenwand.dat")])
    assert result.exit_code == 2
    assert "input file" in result.output
    assert tree_hash(work) == before


def test_guards_of_the_command_line(tmp_path):
    """Refused up front, exit 2, nothing written: NaN limits, an unknown robot, writing programs
    with the thesis' validation-only model, a review page inside the folders under review."""
    work = tmp_path / "cell"
    shutil.copytree(SAMPLES / "kleben_seitenwand", work)
    before = tree_hash(work)
    runner = CliRunner()
    cases = [
        (["optimize", str(work), "-o", str(tmp_path / "o1"), "--max-deviation", "nan"], "finite"),
        (["optimize", str(work), "-o", str(tmp_path / "o2"), "--robot", "foo"], "unknown robot"),
        (["optimize", str(work), "-o", str(tmp_path / "o3"), "--model", "thesis2023"], "--dry-run"),
    ]
    for args, words in cases:
        result = runner.invoke(cli, args)
        assert result.exit_code == 2 and words in result.output, (args, result.output)
        assert not (tmp_path / args[3].rsplit("/", 1)[-1]).exists()
    out = tmp_path / "out"
    assert runner.invoke(cli, ["optimize", str(work), "-o", str(out)]).exit_code == 0
    for page in (work / "review.html", out / "KlebenSeitenwand.src"):
        snapshot = tree_hash(out)
        result = runner.invoke(cli, ["review", str(work), str(out), "-o", str(page)])
        assert result.exit_code == 2 and "outside both" in result.output
        assert tree_hash(out) == snapshot
    assert tree_hash(work) == before
