"""One bad ;@krlopt flag fails its own move (file, line, column of the bad key); the file's other
moves go on; ``skip`` moves are listed as skipped."""

from __future__ import annotations

import json
import shutil

from click.testing import CliRunner

from krlopt.cli import cli
from tests.conftest import SAMPLES

BAD = "  ;@krlopt duration=1.6 slak=0.1"


def palettieren(tmp_path, line: str = BAD, number: int = 72):
    folder = tmp_path / "pal"
    shutil.copytree(SAMPLES / "palettieren", folder)
    src = folder / "Palettieren.src"
    lines = src.read_bytes().decode("latin-1").split("\n")
    assert lines[number - 1].strip() == ";@krlopt duration=1.4"
    lines[number - 1] = line + ("\r" if lines[number - 1].endswith("\r") else "")
    src.write_bytes("\n".join(lines).encode("latin-1"))
    return folder


def run(folder):
    r = CliRunner().invoke(cli, ["optimize", str(folder), "--dry-run", "--format", "json", "--no-progress",
                                 "--jobs", "1"])
    return r, json.loads(r.stdout)


def test_a_bad_key_fails_its_move_only(tmp_path):
    r, doc = run(palettieren(tmp_path))
    assert r.exit_code == 1
    by_file = {}
    for m in doc["moves"]:
        by_file.setdefault(m["file"], []).append(m)
    pal = by_file["Palettieren.src"]
    failed = [m for m in pal if m["status"] == "failed"]
    (bad,) = failed
    column = BAD.index("slak") + 1
    assert f"Palettieren.src:72:{column}: unknown ;@krlopt key 'slak'" in bad["reason"]
    assert bad["line"] > 72  # the flagged motion below the flag
    others = [m for m in pal if m is not bad]
    assert others and all(m["status"] in ("optimized", "unchanged") for m in others)
    assert len(by_file["Umsetzen.src"]) == 2
    s = doc["summary"]
    assert s["failed"] == 1 and s["files_failed"] == 0 and doc["errors"] == []


def test_the_error_is_said_once(tmp_path):
    r = CliRunner().invoke(cli, ["optimize", str(palettieren(tmp_path)), "--dry-run", "--no-progress",
                                 "--jobs", "1"])
    assert r.exit_code == 1
    assert r.output.count("unknown ;@krlopt key 'slak'") == 1, r.output
    assert "1 failed" in r.output.strip().splitlines()[-1] and "file(s) failed" not in r.output


def test_a_bad_value_names_its_key(tmp_path):
    line = "  ;@krlopt duration=1.4 max_deviation=-3"
    _, doc = run(palettieren(tmp_path, line))
    (bad,) = [m for m in doc["moves"] if m["status"] == "failed"]
    where = f"Palettieren.src:72:{line.index('max_deviation') + 1}"
    assert f"{where}: ;@krlopt max_deviation must be" in bad["reason"]


def test_skip_moves_are_listed_as_skipped(tmp_path):
    _, doc = run(palettieren(tmp_path, "  ;@krlopt skip"))
    pal = [m for m in doc["moves"] if m["file"] == "Palettieren.src"]
    (skipped,) = [m for m in pal if m["status"] == "skipped"]
    assert skipped["line"] > 72 and ";@krlopt skip" in skipped["reason"]
    assert len(pal) == 2
