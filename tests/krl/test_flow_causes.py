"""The flow analysis' causes are typed values (krlopt/krl/causes.py): the decisions rest on their
kind, not on their text; string literals are not code; the fixpoints say what happens when they
do not settle."""

from krlopt.krl import flow
from krlopt.krl.causes import Kind
from krlopt.krl.parse import parse_program, parse_src
from krlopt.krl.tree import build_tree


def _starts(tmp_path, text: str):
    path = tmp_path / "prog.src"
    path.write_text(text)
    return {m.line: m.start for m in parse_src(path).motions}


def test_a_call_written_inside_a_string_literal_is_not_a_call(tmp_path):
    s = _starts(tmp_path, 'DEF prog( )\nPTP XP1\nmsg[] = "Gripper(ready)"\nPTP XP2\n'
                          'WAIT FOR STRCOMP(msg[], "Open(1)", TRUE)\nPTP XP3\nEND\n')
    assert s[4].known and s[4].point == "XP1"  # was: "after function Gripper() ... not in this file"
    assert s[6].known and s[6].point == "XP2"


def test_a_real_call_beside_a_string_still_counts(tmp_path):
    s = _starts(tmp_path, 'DEF prog( )\nPTP XP1\nmsg[] = "x"\nok = Gripper("ready")\nPTP XP2\nEND\n')
    assert not s[5].known and "Gripper()" in s[5].reason


def test_every_cause_on_the_paths_is_kept_typed(tmp_path):
    s = _starts(tmp_path, "DEF prog( )\nIF $IN[1] THEN\n  toolA( )\nELSE\n  toolB( )\nENDIF\nPTP XP2\nEND\n")
    info = s[7]
    assert not info.known
    roots = sorted((c.root().kind, c.root().subject) for c in info.causes)
    assert roots == [(Kind.NO_SOURCE, "toolA"), (Kind.NO_SOURCE, "toolB")]
    assert "toolA()" in info.reason and "toolB()" in info.reason


def test_after_call_wraps_the_callee_cause(tmp_path):
    s = _starts(tmp_path, "DEF prog( )\nPTP XP1\nsub( )\nPTP XP2\nEND\nDEF sub( )\nfar( )\nEND\n")
    [cause] = s[4].causes
    assert cause.kind is Kind.AFTER_CALL and cause.subject == "sub" and cause.line == 3
    assert cause.root().kind is Kind.NO_SOURCE and cause.root().subject == "far" and cause.root().line == 7
    assert s[4].reason == ("after CALL sub() at line 3: after CALL far() at line 7: its source is not in "
                           "this file and it is not a KUKA call known not to move")


def test_interrupt_causes_are_typed(tmp_path):
    s = _starts(tmp_path, "DEF prog( )\nINTERRUPT DECL 5 WHEN $IN[1] DO A10( )\nINTERRUPT ON 5\n"
                          "PTP XP1\nPTP XP2\nEND\n")
    info = s[5]
    assert not info.known and info.reason.startswith("interrupt 5 is on (INTERRUPT ON at line 3)")
    [cause] = info.causes
    assert cause.kind is Kind.HANDLER_NO_SOURCE and cause.subject == "A10"


def test_a_routine_fixpoint_that_does_not_settle_is_unknown(tmp_path, monkeypatch):
    monkeypatch.setattr(flow, "MAX_PASSES", 3)  # straight code settles in 3 passes, three nested loops need 4
    straight = _starts(tmp_path, "DEF prog( )\nPTP XP1\nPTP XP2\nEND\n")
    assert straight[3].known and straight[3].point == "XP1"
    looped = _starts(tmp_path, "DEF prog( )\nPTP XP1\nWHILE $IN[1]\n  WHILE $IN[2]\n    WHILE $IN[3]\n"
                               "      PTP XP2\n    ENDWHILE\n  ENDWHILE\nENDWHILE\nPTP XP3\nEND\n")
    assert not looped[10].known and "did not settle within 3 passes" in looped[10].reason
    assert all(c.kind is Kind.NO_FIXPOINT for c in looped[10].causes)


def test_the_entries_fixpoint_that_does_not_settle_is_unknown(tmp_path, monkeypatch):
    (tmp_path / "main.src").write_text("DEF main( )\nPTP XHOME\nwork( )\nEND\n")
    (tmp_path / "work.src").write_text("DEF work( )\nPTP XP1\nEND\n")
    tree = build_tree([tmp_path])
    program = parse_program(tmp_path / "work.src")
    flow.analyse_program(program, tree)
    assert program.motions[0].start.known and program.motions[0].start.point == "XHOME"
    monkeypatch.setattr(flow, "MAX_ENTRY_PASSES", 1)  # the first pass always changes something
    tree = build_tree([tmp_path])
    program = parse_program(tmp_path / "work.src")
    flow.analyse_program(program, tree)
    info = program.motions[0].start
    assert not info.known and "the entries of work() did not settle within 1 passes" in info.reason
