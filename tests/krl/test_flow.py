"""Where a move starts: the flow analysis over every KRL construct, calls, interrupts, and the
cases that must stay unknown or ambiguous (krlopt/krl/cfg.py, flow.py). Each expectation is
worked out by hand from the program text: which paths reach the move, and where each ends."""

import pytest

from krlopt.krl.parse import parse_src


def _starts(tmp_path, text: str, name: str = "prog.src"):
    path = tmp_path / name
    path.write_text(text)
    program = parse_src(path)
    return {m.line: m.start for m in program.motions}


def _prog(body: str, extra: str = "") -> str:
    """A program whose DEF is line 1, so body line k is file line k + 1."""
    return "DEF prog( )\n" + body.strip("\n") + "\nEND\n" + extra


def _known(info, point):
    return info.known and (info.point or "").upper() == point.upper()


# ---- constructs whose paths agree: the start is known -------------------------------------

def test_if_else_both_branches_end_at_the_same_point(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
IF $IN[1] THEN
  PTP XP2
  PTP XP3
ELSE
  PTP XP3
ENDIF
PTP XP4
"""))
    assert _known(s[4], "XP1") and _known(s[7], "XP1")  # both branches start at XP1
    assert _known(s[9], "XP3") and s[9].line in (5, 7)


def test_switch_case_default(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XHOME
SWITCH nr
  CASE 1
    PTP XP1
    PTP XHOME
  CASE 2, 3
    x = 1
  DEFAULT
    PTP XHOME
ENDSWITCH
PTP XP9
"""))
    assert _known(s[5], "XHOME") and _known(s[10], "XHOME")
    assert _known(s[12], "XHOME")  # every case (and DEFAULT) leaves the robot at XHOME


def test_loop_with_exit_and_a_body_that_comes_back(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
LOOP
  PTP XP2
  IF $IN[1] THEN
    EXIT
  ENDIF
  PTP XP1
ENDLOOP
PTP XP3
"""))
    assert _known(s[4], "XP1")  # first pass and every later one come from XP1
    assert _known(s[8], "XP2")
    assert _known(s[10], "XP2")  # the only way out is the EXIT after XP2


def test_for_and_while_without_motion_keep_the_start(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XHOME
FOR i = 1 TO 10
  n = n + i
ENDFOR
WHILE $IN[2]
  WAIT SEC 0.1
ENDWHILE
PTP XP1
"""))
    assert _known(s[9], "XHOME")


def test_repeat_runs_once_at_least(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
REPEAT
  PTP XP2
UNTIL $IN[1]
PTP XP3
"""))
    assert not s[4].known and sorted(s[4].candidates) == ["XP1", "XP2"]
    assert _known(s[6], "XP2")  # REPEAT's body ran before UNTIL lets the program on


def test_goto_over_code_and_dead_code(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
GOTO done
PTP XP2
done:
PTP XP3
"""))
    assert not s[4].known and "no path" in s[4].reason  # jumped over: never runs
    assert _known(s[6], "XP1")


def test_return_halt_continue_and_pulse(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
IF $IN[1] THEN
  PTP XP2
  RETURN
ENDIF
HALT
CONTINUE
PULSE($OUT[3], TRUE, 0.5)
BAS(#INITMOV, 0)
WAIT FOR $IN[4]
PTP XP3
"""))
    assert _known(s[12], "XP1")  # the branch to XP2 returns; HALT, CONTINUE, PULSE, BAS, WAIT keep it


def test_constant_indexed_array_point(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP P[3]
PTP P[ 4 ]
PTP P[i]
PTP XP1
"""))
    assert _known(s[3], "P[3]")
    assert not s[5].known and "expression" in s[5].reason and "P[i]" in s[5].reason


def test_flag_still_overrides(tmp_path):
    s = _starts(tmp_path, _prog("""
IF $IN[1] THEN
  PTP XP1
ELSE
  PTP XP2
ENDIF
;@krlopt start=XP7
PTP XP3
"""))
    assert s[8].known and s[8].from_flag and s[8].point == "XP7" and s[8].line is None


# ---- calls -------------------------------------------------------------------------------

CALLS = """
DEF quiet( )
  $OUT[1] = TRUE
END
DEF park( )
  PTP XPARK
END
DEF either( )
  IF $IN[1] THEN
    PTP XA
  ELSE
    PTP XB
  ENDIF
END
DEF again( )
  PTP XR
  again()
END
"""


def test_calls_transparent_moving_ambiguous_recursive_unknown(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
quiet()
PTP XP2
park()
PTP XP3
either()
PTP XP4
again()
PTP XP5
nowhere(1)
PTP XP6
""", CALLS))
    assert _known(s[4], "XP1")  # quiet() has no motion
    assert _known(s[6], "XPARK")  # park() ends at XPARK
    assert not s[8].known and sorted(s[8].candidates) == ["XA", "XB"]
    assert "XA" in s[8].reason and "XB" in s[8].reason
    assert not s[10].known and "recursive" in s[10].reason
    assert not s[12].known and "nowhere()" in s[12].reason and "not in this file" in s[12].reason


def test_subroutine_starts_where_its_callers_are(tmp_path):
    text = _prog("""
PTP XP1
sub()
PTP XP2
sub()
""", "DEF sub( )\n  PTP XS\nEND\n")
    s = _starts(tmp_path, text)
    # sub() is called at XP1 (line 3) and after XP2 (line 5): two different starts
    assert not s[8].known and sorted(s[8].candidates) == ["XP1", "XP2"]
    assert _known(s[4], "XS")  # and sub() ends at XS
    once = _starts(tmp_path, _prog("PTP XP1\nsub()\n", "DEF sub( )\n  PTP XS\nEND\n"), "once.src")
    assert _known(once[6], "XP1")


def test_subroutine_branch_that_may_not_move(tmp_path):
    s = _starts(tmp_path, _prog("PTP XP1\nsub()\n", """DEF sub( )
  IF $IN[1] THEN
    PTP XS
  ENDIF
  PTP XT
END
"""))
    assert not s[9].known and s[9].candidates == ["XP1", "XS"]
    assert s[9].reason == "paths disagree: XP1 after line 2, before CALL sub() at line 3, XS after line 7"


def test_bas_with_a_motion_argument_is_not_trusted(tmp_path):
    s = _starts(tmp_path, _prog("PTP XP1\nBAS(#MYSTERY, 1)\nPTP XP2\n"))
    assert not s[4].known and "BAS" in s[4].reason


# ---- interrupts --------------------------------------------------------------------------

HANDLERS = """
DEF away( )
  BRAKE
  PTP XSAFE
  RESUME
END
DEF back( )
  BRAKE
  PTP XSAFE
  PTP $POS_INT
END
"""


def test_interrupt_whose_handler_moves_away(tmp_path):
    s = _starts(tmp_path, _prog("""
INTERRUPT DECL 5 WHEN $IN[9] DO away( )
INTERRUPT DECL 6 WHEN $IN[8] DO back( )
PTP XP1
INTERRUPT ON 6
PTP XP2
INTERRUPT ON 5
PTP XP3
INTERRUPT OFF 5
PTP XP4
""", HANDLERS))
    assert _known(s[6], "XP1")  # back() returns to where it interrupted
    assert not s[8].known and "interrupt 5" in s[8].reason and "away()" in s[8].reason
    assert _known(s[10], "XP3")


# ---- must stay unknown or ambiguous ------------------------------------------------------

@pytest.mark.parametrize("body, line", [
    # two branches ending at different points
    ("PTP XP1\nIF $IN[1] THEN\n  PTP XP2\nENDIF\nPTP XP3\n", 6),
    # a loop whose body ends elsewhere
    ("PTP XP1\nWHILE $IN[1]\n  PTP XP2\nENDWHILE\nPTP XP3\n", 4),
    ("PTP XP1\nWHILE $IN[1]\n  PTP XP2\nENDWHILE\nPTP XP3\n", 6),
    # a GOTO into a loop
    ("PTP XP1\nGOTO inside\nLOOP\n  PTP XP2\ninside:\n  PTP XP3\nENDLOOP\n", 7),
    # a SWITCH without DEFAULT where one case moves
    ("PTP XP1\nSWITCH n\nCASE 1\n  PTP XP2\nENDSWITCH\nPTP XP3\n", 7),
])
def test_disagreeing_paths_are_never_guessed(tmp_path, body, line):
    s = _starts(tmp_path, _prog(body))
    info = s[line]
    assert not info.known and len(info.candidates) == 2
    assert info.reason.startswith("paths disagree: ")
    for name in info.candidates:
        assert name in info.reason  # the reason says which path leads where


def test_loop_reason_names_first_pass_and_back_edge(tmp_path):
    s = _starts(tmp_path, _prog("PTP XHOME\nLOOP\n  PTP XP1\n  PTP XP4\nENDLOOP\n"))
    assert s[4].reason == "paths disagree: XHOME after line 2, XP4 after line 5"


def test_point_assignment_propagates(tmp_path):
    s = _starts(tmp_path, _prog("""
xP = XST2
PTP xP
PTP XP3
xP.Z = 500
PTP xP
PTP XP4
xP = $POS_ACT
PTP xP
PTP XP5
"""))
    assert _known(s[4], "XST2") and s[4].label == "xP (= XST2)"
    assert _known(s[7], "XST2") and s[7].edits == (("Z", 500.0),)
    # xP = $POS_ACT where the robot is at XP4 (line 8): PTP xP goes back to XP4 (before: unknown,
    # "known only on the controller")
    assert _known(s[10], "XP4") and s[10].line == 9


def test_assignment_on_one_path_only_is_unknown(tmp_path):
    s = _starts(tmp_path, _prog("""
xP = XST1
IF $IN[1] THEN
  xP = XST2
ENDIF
PTP xP
PTP XP9
"""))
    assert not s[7].known and "assigned differently" in s[7].reason


def test_a_point_assigned_in_a_callee_is_not_its_declared_value(tmp_path):
    path = tmp_path / "prog.src"
    path.write_text(_prog("PTP XP1\nsetp()\nPTP XP2\nPTP XP3\n", "DEF setp( )\n  XP2 = XP9\nEND\n"))
    program = parse_src(path)
    m = {x.line: x for x in program.motions}
    assert _known(m[4].start, "XP1")  # setp() does not move
    assert m[4].target_value is not None and m[4].target_value.kind == "unknown"
    assert not m[5].start.known and "XP2 is assigned in setp() (CALL at line 3)" in m[5].start.reason


def test_functions_in_conditions_that_move(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
IF there() THEN
  PTP XP2
ENDIF
REPEAT
  PTP XP3
UNTIL there()
PTP XP4
""", "DEFFCT BOOL there( )\n  PTP XT\n  RETURN TRUE\nENDFCT\n"))
    assert _known(s[4], "XT")  # the IF condition ran there(), which ends at XT
    assert not s[7].known and sorted(s[7].candidates) == ["XP2", "XT"]  # skipped the IF, or went round
    assert _known(s[9], "XT")  # UNTIL there() is the last thing before XP4
    # there() is entered after XP1 (the IF) and after XP3 (the UNTIL): two starts
    assert not s[12].known and sorted(s[12].candidates) == ["XP1", "XP3"]


def test_a_statement_the_analysis_does_not_know_makes_the_start_unknown(tmp_path):
    # "CALL Sub( )" is no KRL call the analysis recognises; it must not be passed over silently
    s = _starts(tmp_path, _prog("""
PTP XP1
CALL Sub( )
PTP XP2
ON_ERROR_PROCEED
CONTINUE
PTP XP3
"""))
    assert not s[4].known and "'CALL Sub( )'" in s[4].reason and "line 3" in s[4].reason
    assert _known(s[7], "XP2")  # ON_ERROR_PROCEED and CONTINUE do not move


# ---- array elements: an element written with a variable index, by a callee or through a parameter

def test_an_element_assigned_with_a_variable_index_may_be_any_element(tmp_path):
    s = _starts(tmp_path, _prog("""
P[1] = XST1
P[i] = XST2
PTP XHOME
PTP P[1]
PTP XP9
"""))
    # i may be 1: P[1] is XST1 or XST2, so where PTP P[1] ends is not known
    assert _known(s[5], "XHOME")
    assert not s[6].known and "variable index" in s[6].reason


def test_an_element_a_callee_assigns_or_gets_as_parameter_is_not_the_callers(tmp_path):
    s = _starts(tmp_path, _prog("""
P[1] = XST1
Q[2] = XST1
PTP XHOME
setp()
PTP P[1]
PTP XP8
modify(Q[2])
PTP Q[2]
PTP XP9
""", "DEF setp( )\n  P[1] = XST2\nEND\nDEF modify(x:OUT)\n  E6AXIS x\n  x.A1 = 5\nEND\n"))
    assert not s[7].known and "P[...] is assigned in setp()" in s[7].reason  # setp() rewrote P[1]
    assert not s[10].known and "Q[2] is passed to" in s[10].reason  # modify() may have changed Q[2]


# ---- functions wherever an expression runs them, and what they assign ----------------------

MOVES = "DEFFCT BOOL mv( )\n  PTP XM\n  RETURN TRUE\nENDFCT\n"


@pytest.mark.parametrize("statement, helper", [
    ("WAIT FOR mv( )", ""),  # WAIT FOR evaluates its condition
    ("q(mv( ))", "DEF q(b:IN)\n  BOOL b\nEND\n"),  # an argument is evaluated before the call
    # via() returns mv()'s value: its RETURN runs mv()
    ("IF via( ) THEN\n$OUT[1] = TRUE\nENDIF", "DEFFCT BOOL via( )\n  RETURN mv( )\nENDFCT\n"),
])
def test_a_function_that_moves_in_wait_arguments_or_return(tmp_path, statement, helper):
    s = _starts(tmp_path, _prog("PTP XHOME\n" + statement + "\nPTP XP9\n", MOVES + helper))
    line = 3 + statement.count("\n") + 1
    assert _known(s[line], "XM")  # mv() ran after XHOME and ends at XM
    m_line = next(k for k in s if k > line)  # mv()'s PTP XM is entered after XHOME
    assert _known(s[m_line], "XHOME")


def test_return_with_parentheses_leaves_the_function(tmp_path):
    body = "PTP XHOME\nIF f( ) THEN\n$OUT[1] = TRUE\nENDIF\nPTP XP9\n"
    s = _starts(tmp_path, _prog(body, """DEFFCT BOOL f( )
  IF $IN[1] THEN
    RETURN(TRUE)
  ENDIF
  PTP XF
  RETURN(FALSE)
ENDFCT
"""))
    # RETURN(TRUE) leaves f() before PTP XF: f() ends where it started or at XF
    assert not s[6].known and sorted(s[6].candidates) == ["XF", "XHOME"]


def test_what_a_function_in_a_condition_or_a_recursion_assigns_is_unknown_after_the_call(tmp_path):
    cond = _starts(tmp_path, _prog("xP = XST1\nPTP XHOME\nr( )\nPTP xP\nPTP XP9\n", """DEF r( )
  IF f( ) THEN
    $OUT[1] = TRUE
  ENDIF
END
DEFFCT BOOL f( )
  xP = XST2
  RETURN TRUE
ENDFCT
"""))
    assert not cond[6].known and "XP is assigned in r()" in cond[6].reason  # f() rewrote xP
    # a() and b() call each other; a() assigns xP: after b() it is not XST1 any more, whichever
    # of the two the analysis looks at first
    rec = _starts(tmp_path, _prog("PTP XHOME\na( )\nxP = XST1\nb( )\nPTP xP\nPTP XP9\n", """DEF a( )
  xP = XST2
  b( )
END
DEF b( )
  IF $IN[1] THEN
    a( )
  ENDIF
END
"""), "rec.src")
    assert not rec[7].known and "XP is assigned in b()" in rec[7].reason


# ---- RESUME: the program goes on after the call the interrupt stopped ------------------------

FOUND = "DEF found( )\n  INTERRUPT OFF 21\n  BRAKE\n  LIN $POS_INT\n  RESUME\nEND\n"
SEARCH = "DEF search( )\n  LIN XS1\n  LIN XS2\nEND\n"


def test_a_resume_lands_after_the_call_with_the_robot_where_it_stopped(tmp_path):
    # the interrupt is switched off again before XP5, but a RESUME during search() has already
    # left search() between XHOME and XS2: the robot is where the handler left it
    s = _starts(tmp_path, _prog("""
INTERRUPT DECL 21 WHEN $IN[1] DO found( )
PTP XHOME
INTERRUPT ON 21
search( )
INTERRUPT OFF 21
PTP XP5
PTP XP6
""", SEARCH + FOUND))
    assert not s[7].known and "RESUMEs here" in s[7].reason and "found()" in s[7].reason
    assert s[7].candidates == ["XS2"]  # the path without the interrupt
    assert _known(s[8], "XP5")


def test_a_resume_switched_on_and_off_inside_the_callee(tmp_path):
    s = _starts(tmp_path, _prog("""
INTERRUPT DECL 21 WHEN $IN[1] DO found( )
PTP XHOME
search( )
PTP XP5
""", "DEF search( )\n  INTERRUPT ON 21\n  LIN XS1\n  INTERRUPT OFF 21\nEND\n" + FOUND))
    assert not s[5].known and "interrupt 21" in s[5].reason and "RESUMEs here" in s[5].reason


def test_a_resume_lands_in_the_declaring_routine_of_another_file(tmp_path):
    from krlopt.krl.flow import analyse_program
    from krlopt.krl.parse import parse_program
    from krlopt.krl.tree import build_tree

    (tmp_path / "cell.src").write_text("DEF cell( )\nINTERRUPT DECL 21 WHEN $IN[1] DO found( )\n"
                                       "PTP XHOME\nwork( )\nPTP XP5\nPTP XP6\nEND\n" + FOUND)
    (tmp_path / "work.src").write_text("DEF work( )\nstep( )\nEND\n")  # one level between
    (tmp_path / "step.src").write_text("DEF step( )\nINTERRUPT ON 21\nLIN XS1\nINTERRUPT OFF 21\nEND\n")
    tree = build_tree([tmp_path])
    program = parse_program(tmp_path / "cell.src")
    analyse_program(program, tree)
    s = {m.target: m.start for m in program.motions}
    assert not s["XP5"].known and "RESUMEs here" in s["XP5"].reason and "CALL work()" in s["XP5"].reason
    assert _known(s["XP6"], "XP5")


def test_a_function_without_source_in_a_condition_makes_the_start_unknown(tmp_path):
    # the function may move the robot: as a call without source, it is not passed over
    s = _starts(tmp_path, _prog("""
PTP XP1
IF CheckPart(1) THEN
  $OUT[1] = TRUE
ENDIF
PTP XP2
"""))
    assert not s[6].known and "CheckPart()" in s[6].reason and "line 3" in s[6].reason


def test_krl_functions_and_operators_in_conditions_do_not_move(tmp_path):
    s = _starts(tmp_path, _prog("""
PTP XP1
IF (ABS(x) > 1) AND NOT(VARSTATE("y") == #UNKNOWN) THEN
  x = SQRT(COS(x) * SIN(x))
ENDIF
WAIT FOR ($IN[1] OR B_AND(3, 1) == 1)
PTP XP2
"""))
    assert _known(s[7], "XP1")
