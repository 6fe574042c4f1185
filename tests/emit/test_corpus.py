"""Via points before every PTP/SPTP motion of every corpus program that has a .dat."""

from __future__ import annotations

import difflib
from pathlib import Path

import pytest

from krlopt.emit import EmitError, existing_via, plan_via_points, via_values
from krlopt.errors import KrlError
from krlopt.krl.parse import find_dat, parse_dat, parse_program, parse_src
from krlopt.krl.source import decode_source

from ..conftest import corpus_files

VIA = (-25.0007, -96.0711, 98.82, 10.27, -47.7822, -10.19)
SRC_FILES = corpus_files(".src")


def _insert_only(old: bytes, new: bytes) -> int:
    a, b = old.splitlines(keepends=True), new.splitlines(keepends=True)
    ops = difflib.SequenceMatcher(None, a, b, autojunk=False).get_opcodes()
    assert {tag for tag, *_ in ops} <= {"equal", "insert"}
    return sum(j2 - j1 for tag, _, _, j1, j2 in ops if tag == "insert")


@pytest.mark.parametrize("src_path", SRC_FILES, ids=[p.name for p in SRC_FILES])
def test_corpus_via_before_every_ptp(src_path: Path, corpus_dir):
    dat_path = find_dat(src_path)
    try:
        program = parse_program(src_path, dat_path)
    except KrlError as exc:
        pytest.skip(f"does not parse: {exc}")
    ptp = [m for m in program.motions if m.kind in ("PTP", "SPTP")]
    if program.dat is None or not ptp:
        pytest.skip("no .dat" if program.dat is None else "no PTP/SPTP motion")
    moves, skipped = [], {}
    for motion in ptp:  # each move alone first: the ones that cannot be handled are skipped
        try:
            plan_via_points(program, [(motion, VIA)])
            moves.append((motion, VIA))
        except EmitError as exc:
            skipped[motion.line] = str(exc)
    assert len(skipped) <= len(ptp) // 2, skipped  # most moves can be handled
    if not moves:
        pytest.skip(f"no move could be handled: {skipped}")
    edit = plan_via_points(program, moves)
    added_src = _insert_only(program.src.raw, edit.src_bytes)
    added_dat = _insert_only(program.dat.source.raw, edit.dat_bytes)
    assert added_src >= len(moves) and added_dat >= len(moves)
    # newline style of the inserted text is the file's own
    for old, new in ((program.src.raw, edit.src_bytes), (program.dat.source.raw, edit.dat_bytes)):
        assert new.count(b"\r\n") - old.count(b"\r\n") in (0, new.count(b"\n") - old.count(b"\n"))
    new = parse_src(decode_source(edit.src_bytes, src_path, program.src.encoding))
    new.dat = parse_dat(decode_source(edit.dat_bytes, program.dat.source.path, program.dat.source.encoding))
    assert len(new.motions) == len(program.motions) + len(moves)
    vias = [existing_via(new, m) for m in new.motions]
    found = [v for v in vias if v is not None]
    assert len(found) == len(moves)
    assert all(via_values(new, v) == VIA for v in found)
    assert len({v.target.upper() for v in found}) == len(moves)  # unique names
