"""The .dat fast path (krlopt.krl.fastdat) gives exactly the grammar's records: a second
implementation checked against the first on every corpus .dat and on tricky hand-written lines."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from krlopt.errors import KrlSyntaxError
from krlopt.krl.parse import parse_dat
from krlopt.krl.source import decode_source
from tests.conftest import corpus_files

DAT_FILES = corpus_files(".dat")


def _same(fast, slow) -> None:
    assert fast.name == slow.name and fast.is_public == slow.is_public and fast.enddat == slow.enddat
    assert len(fast.declarations) == len(slow.declarations)
    for a, b in zip(fast.declarations, slow.declarations, strict=True):
        assert a == b, (a, b)
        for x, y in ((a.value, b.value),):
            assert type(x) is type(y)
            if hasattr(x, "fields"):
                assert [type(v) for v in x.fields.values()] == [type(v) for v in y.fields.values()]


@pytest.mark.parametrize("path", DAT_FILES, ids=[p.name for p in DAT_FILES])
def test_fast_path_equals_grammar_on_corpus(corpus_dir, path):
    _same(parse_dat(path), parse_dat(path, fast=False))


TRICKY = """DEFDAT tricky PUBLIC
DECL E6POS XP1={X 1,Y -2.5,Z +3E2,A .5,B 0,C 0,S 'B110',T 'H1F',E1 0.0} ; comment {x}
DECL GLOBAL E6AXIS XA={A1 0,A2 -90}
E6AXIS XB={A1 1}
DECL FDAT FP1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE,POINT2[ ] " ; {,} ",TQ_STATE FALSE}
DECL PDAT PPDAT1={ }
DECL E6POS XP2={E6POS: X 1}
DECL E6POS XP3={X -  1}
DECL LOAD L={M 1,CM {X 1}}
XP1={X 5}
DECL E6AXIS XP4={A1 1e400, A2 TRUE}
  DECL  PDAT  Pä={VEL 100}\r
ENDDAT
"""


def test_fast_path_equals_grammar_on_tricky_lines():
    src = decode_source(TRICKY.encode("utf-8"), "tricky.dat")
    _same(parse_dat(src), parse_dat(src, fast=False))


_FIELD_VALUES = st.sampled_from(["1", "-1", "+2.5", ".5", "1e3", "1.5E-2", '"a;b"', '""', "#BASE", "TRUE",
                                 "false", "'B101'", "'H0F'", "''", "1.5e", "{X 1}", "- 1", "x"])


@settings(max_examples=200, derandomize=True, deadline=None, database=None)
@given(st.lists(st.tuples(st.sampled_from(["X", "A1", "POINT2[]", "S", "vel", "TRUE"]), _FIELD_VALUES),
                max_size=5),
       st.sampled_from(["DECL E6POS", "E6AXIS", "DECL GLOBAL FDAT", "GLOBAL DECL PDAT", "DECL CONST POS"]),
       st.sampled_from(["", " ; c", "\t", ";"]))
def test_fast_path_equals_grammar_on_random_lines(fields, head, tail):
    body = ",".join(f"{k} {v}" for k, v in fields)
    text = f"DEFDAT r\n{head} XQ={{{body}}}{tail}\nENDDAT\n"
    src = decode_source(text.encode(), "r.dat")
    try:
        slow = parse_dat(src, fast=False)
    except KrlSyntaxError as exc:
        with pytest.raises(KrlSyntaxError) as fast_exc:
            parse_dat(src)
        assert (fast_exc.value.line, fast_exc.value.column) == (exc.line, exc.column)
        return
    _same(parse_dat(src), slow)
