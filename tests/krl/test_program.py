"""Motions, inline forms, flags, declarations, start analysis, errors — on small files."""

# ruff: noqa: E501  (real inline-form lines are longer than 110 characters)
import pytest

from krlopt.errors import KrlDataError, KrlSyntaxError
from krlopt.krl.parse import parse_dat, parse_program, parse_src
from krlopt.krl.source import decode_source

INLINE = """&ACCESS RVP
&REL 1
DEF main( )
;FOLD INI
  BAS (#INITMOV,0 )
;ENDFOLD (INI)
;@krlopt duration=1.2
;FOLD PTP P1 CONT Vel=80 % PDAT1 Tool[1] Base[0];%{PE}%R 8.3.48,%MKUKATPBASIS,%CMOVE,%VPTP,%P 1:PTP, 2:P1, 3:C_DIS, 5:80, 7:PDAT1
$BWDSTART=FALSE
PDAT_ACT=PPDAT1
FDAT_ACT=FP1
BAS(#PTP_PARAMS,80)
PTP XP1 C_DIS
;ENDFOLD
WAIT SEC 0.5
INTERRUPT DECL 3 WHEN $IN[1] DO stop_it()
ptp {A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0} c_ptp c_ptp
IF $IN[2] THEN
  LIN XP2
ELSE
  CIRC XAUX, XP3, CA 90 C_VEL
ENDIF
SPTP XP4 WITH $VEL_AXIS[1] = SVEL_JOINT(50.0)
;@krlopt start=XP12 skip
PTP_REL {A1 10}
PTP XP5
mark:
PTP XP6
foo(1, ,3)
PTP XP7
END
DEFFCT INT helper(x:IN)
  INT x
  PTP XP8
  RETURN x
ENDFCT
"""


def _program(text, name="main.src"):
    return parse_src(decode_source(text.encode(), name))


def test_motions_kinds_targets_and_inline_form():
    p = _program(INLINE)
    kinds = [m.kind for m in p.motions]
    assert kinds == ["PTP", "PTP", "LIN", "CIRC", "SPTP", "PTP_REL", "PTP", "PTP", "PTP", "PTP"]
    first = p.motions[0]
    assert (first.target, first.approximation, first.vel_percent, first.pdat, first.fdat) == (
        "XP1", "C_DIS", 80.0, "PPDAT1", "FP1")
    assert first.inline_form.point_name == "P1" and first.inline_form.version == "8.3.48"
    assert first.inline_form.params["3"] == "C_DIS" and first.inline_form.marker == "PE"
    assert first.flag.options == {"duration": "1.2"}
    assert p.folds_used
    literal = p.motions[1]
    assert literal.target is None and literal.target_literal.number("A2") == -90.0
    assert literal.approximation == "C_PTP"
    circ = p.motions[3]
    assert (circ.aux_point, circ.target, circ.approximation) == ("XAUX", "XP3", "C_VEL")
    assert p.motions[4].vel_percent == 50.0
    assert [r.name for r in p.routines] == ["main", "helper"] and p.routines[1].kind == "DEFFCT"
    assert p.src_declarations[0].name == "x" and p.src_declarations[0].type_name == "INT"


def test_spans_are_exact():
    p = _program(INLINE)
    text = p.src.text
    first = p.motions[0]
    assert text[first.statement.start:first.statement.end] == "PTP XP1 C_DIS"
    block = text[first.block.start:first.block.end]
    assert block.startswith(";FOLD PTP P1") and block.endswith(";ENDFOLD\n")
    lit = p.motions[1]
    assert text[lit.block.start:lit.block.end] == "ptp {A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0} c_ptp c_ptp\n"
    assert lit.statement.line == lit.block.line == 17


def test_start_analysis():
    p = _program(INLINE)
    s = [m.start for m in p.motions]
    assert not s[0].known and s[0].reason == "first motion of routine main"
    assert s[1].known and s[1].point == "XP1"  # WAIT and INTERRUPT DECL do not break
    # both branches of the IF start where the literal PTP at line 17 ends
    assert s[2].known and s[2].literal is not None and s[2].line == 17
    assert s[3].known and s[3].literal is not None and s[3].line == 17
    # after ENDIF the branches disagree: skipped, and the reason says which path leads where
    assert not s[4].known and s[4].candidates == ["XP2", "XP3"]
    assert s[4].reason == "paths disagree: XP2 after line 19, XP3 after line 21"
    assert s[5].known and s[5].from_flag and s[5].point == "XP12" and s[5].line is None
    # PTP_REL {A1 10} from XP4 (before: "after a relative move at line 25", unknown)
    assert s[6].known and s[6].point == "XP4" and [r.literal_key for r in s[6].relative] == ["{A1 10}"]
    assert s[6].label == "XP4 moved by {A1 10} (line 25)"
    assert s[7].known and s[7].point == "XP5"  # the label is reached only by falling through
    assert not s[8].known and s[8].reason.startswith("after CALL foo() at line 29: its source is not in")
    assert not s[9].known and s[9].reason == "first motion of routine helper"


def _flag_error(program):
    """The error of the program's one flag that does not parse (its move fails, the file parses)."""
    (error,) = [m.flag.error for m in program.motions if m.flag is not None and m.flag.error is not None]
    assert isinstance(error, KrlDataError)
    return error


def test_unknown_flag_key_names_file_line_and_column():
    text = INLINE.replace(";@krlopt duration=1.2", ";@krlopt duration=1.2 speed=3")
    error = _flag_error(_program(text, "x.src"))
    assert (str(error.path), error.line, error.column) == ("x.src", 7, 23) and "speed" in error.message


@pytest.mark.parametrize("bad", ["duration=0", "duration=abc", "max_deviation=-1", "skip=maybe"])
def test_bad_flag_values(bad):
    assert _flag_error(_program(INLINE.replace("duration=1.2", bad))).column == 10


def test_flag_not_above_a_motion_is_an_error():
    text = INLINE.replace("WAIT SEC 0.5", ";@krlopt\nWAIT SEC 0.5")
    with pytest.raises(KrlDataError) as info:
        _program(text)
    assert info.value.line == 15


def test_syntax_error_is_located():
    text = "DEF a( )\nIF x THEN\nPTP XP1\nEND\n"
    with pytest.raises(KrlSyntaxError) as info:
        _program(text, "bad.src")
    err = info.value
    assert err.line == 4 and err.column == 1 and err.context.startswith("END\n^")
    # what is missing, in KRL's words rather than the grammar's terminal names (ENDIF_KW)
    assert "(expected ELSE, ENDIF)" in str(err)
    assert "_KW" not in str(err)


def test_syntax_error_names_what_is_expected_in_krl_words(tmp_path):
    dat = tmp_path / "bad.dat"
    dat.write_text("DEFDAT bad\nDECL E6POS XP1={A1 0,A2 -90,,A3 90}\nENDDAT\n")
    with pytest.raises(KrlSyntaxError) as info:
        parse_dat(dat)
    assert info.value.line == 2 and info.value.column == 29
    assert "unexpected ','" in str(info.value) and "(expected a field name)" in str(info.value)


def test_dat_declarations(tmp_path):
    dat = tmp_path / "main.dat"
    dat.write_text(
        "&ACCESS RVP\nDEFDAT MAIN PUBLIC\n;FOLD EXTERNAL DECLARATIONS\nEXT BAS (BAS_COMMAND :IN,REAL :IN)\n"
        ";ENDFOLD\nDECL E6POS XP1={X 1,Y 2,Z 3,A 0,B 90,C 0,S 6,T 18,E1 0}\n"
        "DECL GLOBAL CONST E6AXIS XHOME={A1 0,A2 -90,A3 90,A4 0,A5 0,A6 0}\n"
        'DECL FDAT FP1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE,POINT2[] " ;{}",TQ_STATE FALSE}\n'
        "DECL PDAT PPDAT1={VEL 100,ACC 100,APO_DIST 100,APO_MODE #CDIS,GEAR_JERK 50,EXAX_IGN 0}\n"
        "INT counter=3\nDECL REAL r[2]\nr[1]=1.0E-3\nGLOBAL STRUC MYT INT a, REAL b\nENDDAT\n")
    d = parse_dat(dat)
    assert d.name == "MAIN" and d.is_public
    assert d.find("xp1").value.get("T") == 18
    home = d.find("XHOME")
    assert home.is_global and home.is_const and home.type_name == "E6AXIS"
    assert d.find("FP1").value.get("POINT2[]") == " ;{}"
    assert d.find("PPDAT1").value.get("APO_MODE") == "#CDIS"
    assert d.find("counter").value == 3
    assign = [x for x in d.declarations if x.index == (1,)][0]
    assert assign.name == "r" and assign.value == 0.001 and assign.type_name == "REAL"
    assert d.source.text[d.enddat.start:d.enddat.end] == "ENDDAT\n"
    prog = parse_program(tmp_path / "main.dat" if False else _write_src(tmp_path), None)
    assert prog.dat is not None and prog.find_point("XP1").type_name == "E6POS"


def _write_src(tmp_path):
    path = tmp_path / "main.src"
    path.write_text("DEF main( )\nPTP XHOME\nEND\n")
    return path


@pytest.mark.parametrize("words, message", [
    ("duration=0.001", "duration must be a number from 0.05 to 600"),
    ("duration=1e9", "duration must be a number from 0.05 to 600"),
    ("max_deviation=nan", "max_deviation must be a number"),
    ("duration=1.2 duration=2", "duration given twice"),
])
def test_implausible_or_repeated_flag_values_are_located_errors(tmp_path, words, message):
    from krlopt.errors import KrlDataError
    from krlopt.krl.parse import parse_src

    src = tmp_path / "F.src"
    src.write_text(f"DEF F( )\n  PTP XA\n  ;@krlopt {words}\n  PTP XB\nEND\n", encoding="ascii")
    (motion,) = [m for m in parse_src(src).motions if m.flag is not None]
    error = motion.flag.error
    assert isinstance(error, KrlDataError)
    bad_word = words.split()[-1]  # the repeated key is the second word
    assert message in str(error) and error.line == 3
    assert error.column == len("  ;@krlopt ") + words.rindex(bad_word) + 1
