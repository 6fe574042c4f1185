"""Fuzzing the front end and the pipeline with mutated corpus files (Hypothesis, fixed seed).

Mutations: byte flips, deletions, duplications, truncation and inserted KRL-ish tokens. The
parsers may only raise krlopt's own errors; ``process_program`` never raises; ``krlopt scan``
never lets a traceback through. The quick variant runs by default; ``pytest -m slow`` runs
5000 mutated inputs. Files above 20 kB are left out to keep the run short (79 of 87 files).
Also: every via point planned before a random corpus PTP move re-parses and holds its values.
"""

from __future__ import annotations

import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from krlopt.cli import cli
from krlopt.emit import EmitError, existing_via, plan_via_point, via_values
from krlopt.errors import KrlError
from krlopt.krl.parse import find_dat, parse_dat, parse_program, parse_src
from krlopt.krl.source import decode_source
from krlopt.pipeline import ProgramJob, Settings, process_program
from krlopt.results import STATUSES
from krlopt.robot.description import load_robot
from tests.conftest import corpus_files

FILES = [p for p in corpus_files(".src", ".dat", ".sub") if p.stat().st_size < 20_000]
TOKENS = [
    b"DEF ", b"END\n", b"ENDFCT", b"DEFDAT X\n", b"ENDDAT\n", b";FOLD PTP P1;%{PE}\n", b";ENDFOLD\n",
    b";@krlopt\n", b";@krlopt duration=1.2\n", b";@krlopt bogus=1\n", b";@krlopt duration=nan\n",
    b"{", b"}", b",", b"\"", b";", b"\n", b"\r\n", b"\r", b"\x00", b"\xff\xfe", b"\xef\xbb\xbf", b"\xe4",
    b"PTP XP1\n", b"PTP {A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\n", b"LIN_REL {X 10}\n", b"CIRC XP1, XP2\n",
    b"DECL E6AXIS XP1={A1 1e400,A2 -90}\n", b"DECL E6POS XP1={X 9e9,Y 0,Z 0,A 0,B 0,C 0,S 2,T 35}\n",
    b"DECL FDAT FP1={TOOL_NO 99,BASE_NO 77}\n", b"IF TRUE THEN\n", b"ENDIF\n", b"SWITCH a\n", b"CASE 1\n",
    b"FOR i=1 TO 3\n", b"GOTO L\n", b"L:\n", b"WAIT FOR TRUE\n", b"&ACCESS RVP\n", b"A1 ", b"E6AXIS ",
    b"#CDIS", b"'B101'", b"-", b"1.5e", b"[", b"]", b"=", b"$", b"DECL ", b"GLOBAL ", b"STRUC s INT a\n",
]


@cache
def _bytes(path: Path) -> bytes:
    return path.read_bytes()


@st.composite
def mutations(draw) -> tuple[Path, bytes]:
    """A corpus file and its bytes after 1 to 4 random mutations."""
    path = draw(st.sampled_from(FILES))
    data = bytearray(_bytes(path))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(("flip", "delete", "duplicate", "truncate", "insert", "insert")))
        pos = draw(st.integers(0, len(data)))
        if op == "flip" and data:
            data[min(pos, len(data) - 1)] = draw(st.integers(0, 255))
        elif op == "delete":
            del data[pos:pos + draw(st.integers(1, 64))]
        elif op == "duplicate":
            data[pos:pos] = data[pos:pos + draw(st.integers(1, 200))]
        elif op == "truncate":
            del data[pos:]
        else:
            data[pos:pos] = draw(st.sampled_from(TOKENS))
    return path, bytes(data)


def _check(path: Path, data: bytes, with_scan: bool) -> None:
    with tempfile.TemporaryDirectory(prefix="krlopt-fuzz-") as tmp:
        folder = Path(tmp)
        target = folder / path.name
        target.write_bytes(data)
        partner = None
        if path.suffix.lower() == ".src":
            original = find_dat(path)
            if original is not None:
                partner = folder / original.name
                partner.write_bytes(_bytes(original))
        parse = parse_dat if path.suffix.lower() == ".dat" else parse_src
        try:
            parse(target)
        except KrlError:
            pass
        if path.suffix.lower() == ".dat":
            try:
                parse_program(None, target)
            except KrlError:
                pass
        else:
            job = ProgramJob(name=target.stem, src=target, dat=partner, src_rel=target.name,
                             dat_rel=partner.name if partner else None)
            outcome = process_program(job, Settings(dry_run=True))
            assert all(m.status in STATUSES for m in outcome.moves)
            assert all(f.status in ("written", "copied", "unchanged", "failed", "dry-run")
                       for f in outcome.files)
            assert not any("internal error" in (f.error or {}).get("message", "") for f in outcome.files)
            assert not any("internal error" in m.reason for m in outcome.moves)
        if with_scan:
            result = CliRunner().invoke(cli, ["scan", str(folder), "--format", "json"])
            assert result.exit_code in (0, 1, 2), result.output
            assert result.exception is None or isinstance(result.exception, SystemExit), result.exception


needs_corpus = pytest.mark.skipif(not FILES, reason="the KRL corpus (../shared/corpus/krl) is absent")
FUZZ = dict(derandomize=True, deadline=None, database=None,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@needs_corpus
@settings(max_examples=120, **FUZZ)
@given(mutations())
def test_fuzz_quick(case):
    _check(*case, with_scan=True)


@needs_corpus
@pytest.mark.slow
@settings(max_examples=5000, **FUZZ)
@given(mutations(), st.integers(0, 9))
def test_fuzz_5000(case, scan_every):
    _check(*case, with_scan=scan_every == 0)


# ---- every inserted via fold re-parses ---------------------------------------------------------

@cache
def _ptp_programs():
    out = []
    for src in corpus_files(".src"):
        try:
            program = parse_program(src, find_dat(src))
        except KrlError:
            continue
        moves = [i for i, m in enumerate(program.motions) if m.kind in ("PTP", "SPTP")]
        if program.dat is not None and moves:
            out.append((src, moves))
    return out


@pytest.mark.skipif(not corpus_files(".src"), reason="the KRL corpus (../shared/corpus/krl) is absent")
@settings(max_examples=60, derandomize=True, deadline=None, database=None)
@given(st.data())
def test_inserted_via_reparses_with_its_values(data):
    programs = _ptp_programs()
    src, moves = data.draw(st.sampled_from(programs))
    program = parse_program(src, find_dat(src))
    motion = program.motions[data.draw(st.sampled_from(moves))]
    desc = load_robot(None)
    via = [data.draw(st.floats(float(lo), float(hi), allow_nan=False))
           for lo, hi in zip(desc.axis_min_deg, desc.axis_max_deg, strict=True)]
    try:
        edit = plan_via_point(program, motion, via)
    except EmitError as exc:  # a layout krlopt refuses to edit: refused loudly, never half-done
        assert exc.path is not None
        return
    new = parse_src(decode_source(edit.src_bytes, src, program.src.encoding))
    new.dat = parse_dat(decode_source(edit.dat_bytes, program.dat.source.path, program.dat.source.encoding))
    assert len(new.motions) == len(program.motions) + 1
    found = [v for v in (existing_via(new, m) for m in new.motions) if v is not None]
    assert len(found) >= 1
    written = via_values(new, next(v for v in found if v.target.upper() == "X" + edit.via_name.upper()))
    assert np.allclose(written, np.float32(via), rtol=0, atol=1e-4)
    assert all(lo <= w <= hi for w, lo, hi in zip(written, desc.axis_min_deg, desc.axis_max_deg, strict=True))
