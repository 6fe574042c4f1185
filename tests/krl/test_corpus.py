"""Every corpus file parses; motion spans cut from the original bytes; via-fold insertion."""

from __future__ import annotations

import re

import pytest

from krlopt.krl.parse import parse_dat, parse_src
from krlopt.krl.source import decode_source, read_source
from tests.conftest import corpus_files

SRC_FILES = corpus_files(".src", ".sub")
DAT_FILES = corpus_files(".dat")
ALL_FILES = SRC_FILES + DAT_FILES
_ids = [p.name for p in ALL_FILES]

VIA_FOLD = (";FOLD PTP ViaJustOptUp CONT Vel=100 % PDAT8 Tool[1] Base[0];%{PE}%R 8.3.48,%MKUKATPBASIS,"
            "%CMOVE,%VPTP,%P 1:PTP, 2:ViaJustOptUp, 3:C_DIS, 5:100, 7:PDAT8{nl}$BWDSTART=FALSE{nl}"
            "PDAT_ACT=PPDAT8{nl}FDAT_ACT=FViaJustOptUp{nl}BAS(#PTP_PARAMS,100){nl}PTP XViaJustOptUp C_DIS{nl}"
            ";ENDFOLD{nl}")


@pytest.mark.parametrize("path", ALL_FILES, ids=_ids)
def test_round_trip_bytes(corpus_dir, path):
    src = read_source(path)
    assert (b"\xef\xbb\xbf" if src.bom else b"") + src.encode(src.text) == src.raw
    assert src.byte_offset(len(src.text)) == len(src.raw)


@pytest.mark.parametrize("path", SRC_FILES, ids=[p.name for p in SRC_FILES])
def test_src_parses_and_spans_are_exact(corpus_dir, path):
    program = parse_src(path)
    src = program.src
    assert program.routines, "every corpus .src/.sub has at least one DEF"
    for m in program.motions:
        stmt = src.raw[src.byte_offset(m.statement.start):src.byte_offset(m.statement.end)]
        text = stmt.decode(src.encoding.replace("-sig", ""))
        assert re.match(r"(S?PTP|S?LIN|S?CIRC|SPL)(_REL)?\b", text, re.I), text
        assert text == text.strip() and "\n" not in text
        block = src.text[m.block.start:m.block.end]
        assert block.endswith("\n") or m.block.end == len(src.text)
        assert m.block.start == 0 or src.text[m.block.start - 1] == "\n"
        if m.inline_form is not None:
            assert block.lstrip().upper().startswith(";FOLD")
            assert re.search(r";\s*ENDFOLD[^\n]*\n?$", block, re.I)
        else:
            assert block.strip() == src.text[m.statement.start:m.statement.end].strip() or ";" in block
        assert m.block.start <= m.statement.start < m.statement.end <= m.block.end


@pytest.mark.parametrize("path", DAT_FILES, ids=[p.name for p in DAT_FILES])
def test_dat_parses(corpus_dir, path):
    dat = parse_dat(path)
    text = dat.source.text
    for decl in dat.declarations:
        assert text[decl.span.start:decl.span.end] == decl.text
    if re.search(r"^\s*ENDDAT", text, re.I | re.M):
        assert text[dat.enddat.start:dat.enddat.end].strip().upper().startswith("ENDDAT")


def test_corpus_totals(corpus_dir):
    motions = sum(len(parse_src(p).motions) for p in SRC_FILES)
    assert len(ALL_FILES) == 87  # every KRL file of the corpus (SOURCES.tsv lists 87)
    assert motions >= 250


@pytest.mark.parametrize("path", [p for p in SRC_FILES if p.stat().st_size < 60000][:40],
                         ids=lambda p: p.name)
def test_inserting_a_via_fold_adds_one_motion(corpus_dir, path):
    program = parse_src(path)
    if not program.motions:
        pytest.skip("no motions")
    src = program.src
    for motion in program.motions[:: max(1, len(program.motions) // 3)]:
        at = src.byte_offset(motion.block.start)
        fold = src.encode(VIA_FOLD.replace("{nl}", src.newline))
        new_raw = src.raw[:at] + fold + src.raw[at:]
        again = parse_src(decode_source(new_raw, path, encoding=src.encoding if not src.bom else None))
        assert len(again.motions) == len(program.motions) + 1
        via = [m for m in again.motions if m.target == "XViaJustOptUp"]
        assert len(via) == 1 and via[0].inline_form.point_name == "ViaJustOptUp"
        cut = again.src.raw[again.src.byte_offset(via[0].block.start):again.src.byte_offset(via[0].block.end)]
        assert cut == fold
        assert new_raw[:at] == src.raw[:at] and new_raw[at + len(fold):] == src.raw[at:]
        # the motion we inserted before now starts at the via point (same straight line)
        nxt = next(m for m in again.motions if m.statement.start > via[0].statement.start)
        assert nxt.text == motion.text
