"""Output a reader cannot misread: no thousands separators, no empty headers, cut text marked,
the default via of `simulate` said, aggregate errors naming what the field takes."""

from __future__ import annotations

import json
import re

from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.commands._common import clip
from tests.fleet.helpers import move, write_inventory, write_report

START = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}"
END = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_fleet_table_has_no_thousands_separator(tmp_path):
    # 1000 robots x 4560 J... : figures in the thousands
    inv = write_inventory(tmp_path / "inv.csv", [["R1", "KlebenSeitenwand", "1000", "2400", "250", "1"]])
    rep = write_report(tmp_path / "p.csv", [move("KlebenSeitenwand", 4560.0)], extra={"dry_run": "True"})
    r = run("fleet", inv, "--savings", rep)
    assert r.exit_code == 0, r.output
    assert "4560.0" in r.stdout
    assert not re.search(r"\d,\d{3}", r.stdout), r.stdout  # a German reader takes 4,560 for 4.56


def test_scan_without_programs_prints_no_header(tmp_path):
    (tmp_path / "notes.txt").write_text("nothing\n")
    r = run("scan", tmp_path)
    assert r.exit_code == 2
    assert r.stdout == "" and "no KRL programs found" in r.stderr


def test_clip_marks_cut_text():
    assert clip("XP1", 32) == "XP1"
    cut = clip("{X 1304.11785,Y 1489.80062,Z 1249.59496,A -6.70406881}", 32)
    assert len(cut) == 32 and cut.endswith("\u2026") and cut.startswith("{X 1304.11785")


def test_scan_table_marks_a_cut_literal(tmp_path):
    literal = "{X 1304.11785,Y 1489.80062,Z 1249.59496,A -6.70406881,B 89.3796323,C -7.15241095}"
    (tmp_path / "P.src").write_text(f"DEF P( )\nPTP {literal}\nEND\n")
    r = run("scan", tmp_path)
    row = next(line for line in r.stdout.splitlines() if line.startswith("P "))
    assert "{X 1304.11785" in row and "\u2026" in row and literal not in row
    doc = json.loads(run("scan", tmp_path, "--format", "json").stdout)
    assert doc["programs"][0]["motions"][0]["target"] == literal  # JSON keeps it whole


def test_simulate_says_it_put_in_a_midpoint_via():
    r = run("simulate", "--start", START, "--end", END, "--format", "json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["via_source"] == "midpoint"
    mid = [(a + b) / 2 for a, b in zip([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7],
                                       [-7.61, -119.27, 88.49, 10.27, 32.41, -10.19], strict=True)]
    assert all(abs(a - b) < 1e-9 for a, b in zip(doc["via_deg"], mid, strict=True))
    table = run("simulate", "--start", START, "--end", END).stdout
    assert "midpoint" in table and "--no-via" in table
    assert json.loads(run("simulate", "--start", START, "--end", END, "--no-via", "--format", "json")
                      .stdout)["via_source"] == "none"
    given = run("simulate", "--start", START, "--end", END, "--via", START.replace("-53.8", "-40"),
                "--format", "json")
    assert json.loads(given.stdout)["via_source"] == "given"


def test_a_bad_axis_value_names_what_the_field_takes():
    r = run("simulate", "--start", START.replace("-53.8", "x"), "--end", END)
    assert r.exit_code == 2
    assert "A1 takes a number" in r.output and "got 'x'" in r.output
    assert "a bit value" not in r.output
    r = run("simulate", "--start", START.replace("-53.8", ""), "--end", END)
    assert "A1 takes a number" in r.output and "bit value" not in r.output
