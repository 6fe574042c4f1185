"""Which moves are worked on and how a move that cannot be is reported."""

from __future__ import annotations

import json

from click.testing import CliRunner

from krlopt.cli import cli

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
    assert [m["line"] for m in moves] == [2]
