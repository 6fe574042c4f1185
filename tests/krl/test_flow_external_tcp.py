"""External-TCP mode (``$IPO_MODE = #TCP``, FDAT ``IPO_FRAME #TCP``): the tool is stationary and
the base is on the flange, so a Cartesian point is not where the flange's tool goes. krlopt does
not model it: such a Cartesian target is "end unknown", the reason naming the file, the line and
the mode; an axis target (E6AXIS) is the same axes whatever the mode. Each expectation is read
off the program text by hand: which mode each move runs in."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.errors import KrlDataError
from krlopt.jointspace import resolve_end
from krlopt.krl.config import load_config
from krlopt.krl.flow import external_tcp
from krlopt.krl.parse import parse_program
from krlopt.krl.tree import build_tree
from krlopt.robot.description import load_robot

from .test_flow_tools import CONFIG, DAT, J

TCP_DAT = DAT.replace("ENDDAT", """DECL FDAT FP1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #TCP}
DECL FDAT FXAX={TOOL_NO 1,BASE_NO 0,IPO_FRAME #TCP}
DECL FDAT FBASE1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE}
DECL PDAT PPDAT1={VEL 100,ACC 100,APO_DIST 100}
ENDDAT""")


def _program(root, body: str):
    root.mkdir(parents=True, exist_ok=True)
    (root / "prog.src").write_text("DEF prog( )\n" + body.strip("\n") + "\nEND\n")
    (root / "prog.dat").write_text(TCP_DAT)
    (root / "$config.dat").write_text(CONFIG)
    program = parse_program(root / "prog.src")
    build_tree([root], programs=[program])
    return program


def _end(root, body: str):
    """The last motion's end in axes, as optimize resolves it."""
    program = _program(root, body)
    return resolve_end(load_robot(None), program, program.motions[-1], load_config(root / "$config.dat"))[0]


def _fold(point: str, fdat: str) -> str:
    return f""";FOLD PTP {point} Vel=100 % PPDAT1 Tool[1] Base[0];%{{PE}}
$BWDSTART=FALSE
PDAT_ACT=PPDAT1
FDAT_ACT={fdat}
BAS(#PTP_PARAMS,100)
PTP X{point}
;ENDFOLD"""


def test_an_fdat_with_ipo_frame_tcp_makes_a_cartesian_end_unknown(tmp_path):
    """PTP XP1 with FP1 (IPO_FRAME #TCP): P1 is J's TCP under tool 1 as a flange tool, which is
    not where the robot goes with a stationary tool; the reason names FP1, prog.dat's line and
    the mode. The same fold with FBASE1 (#BASE) resolves P1 to J."""
    body = "PTP XAX\n" + _fold("P1", "FP1").replace("PTP XP1", "PTP P1")
    with pytest.raises(KrlDataError, match=r"FP1 at line 9 of prog.dat has IPO_FRAME #TCP: external-TCP"):
        _end(tmp_path, body)
    end = _end(tmp_path, body.replace("FDAT_ACT=FP1", "FDAT_ACT=FBASE1"))
    assert np.allclose(end.axes, J, atol=1e-6)


def test_an_axis_target_is_unaffected(tmp_path):
    """PTP XAX (E6AXIS) under $IPO_MODE = #TCP, and with an FDAT of #TCP: the same axes."""
    axes = np.array([0.0, -90.0, 90.0, 0.0, 30.0, 0.0])
    assert np.allclose(_end(tmp_path, "PTP XAX\n$IPO_MODE = #TCP\nPTP XAX").axes, axes)
    assert np.allclose(_end(tmp_path / "b", "PTP XAX\n" + _fold("AX", "FXAX")).axes, axes)


def test_an_ipo_mode_assignment_before_the_move(tmp_path):
    """$IPO_MODE = #TCP (line 3) before PTP P1: unknown, naming prog.src line 3; #BASE after it
    restores the mode and P1 is J again; without any assignment P1 is J."""
    with pytest.raises(KrlDataError, match=r"\$IPO_MODE = #TCP at line 3 of prog.src: external-TCP mode"):
        _end(tmp_path, "PTP XAX\n$IPO_MODE = #TCP\n$TOOL = TOOL_DATA[1]\nPTP P1")
    restored = "PTP XAX\n$IPO_MODE = #TCP\nPTP XAX\n$IPO_MODE = #BASE\n$TOOL = TOOL_DATA[1]\nPTP P1"
    end = _end(tmp_path / "b", restored)
    assert np.allclose(end.axes, J, atol=1e-6)
    assert np.allclose(_end(tmp_path / "c", "PTP XAX\n$TOOL = TOOL_DATA[1]\nPTP P1").axes, J, atol=1e-6)


def test_a_plain_statement_does_not_take_the_mode_from_an_fdat_of_its_name(tmp_path):
    """PTP XP1 written by hand (no inline form) after $IPO_MODE = #TCP runs in that mode even
    where an FDAT FP1 of #BASE exists: only an inline form sets the mode from its FDAT."""
    dat = TCP_DAT.replace("DECL FDAT FP1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #TCP}",
                          "DECL FDAT FP1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE}")
    dat = dat.replace("DECL E6POS P1=", "DECL E6POS XP1=")
    program = _program(tmp_path, "PTP XAX\n$IPO_MODE = #TCP\nPTP XP1")
    (tmp_path / "prog.dat").write_text(dat)
    program = parse_program(tmp_path / "prog.src")
    assert "$IPO_MODE = #TCP at line 3" in external_tcp(program, program.motions[-1])


@pytest.mark.parametrize(("body", "expected"), [
    ("PTP XAX\nIF $IN[1] THEN\n  $IPO_MODE = #TCP\n  PTP XAX\nELSE\n  PTP P1\nENDIF",
     "set at line 4 of prog.src, in another branch than it"),
    ("PTP XAX\n$IPO_MODE = #BASE\nIF $IN[1] THEN\n  $IPO_MODE = #TCP\n  PTP XAX\nENDIF\nPTP P1",
     "set at line 5 of prog.src, in a branch or loop that ends before it"),
    ("PTP XAX\nIF $IN[1] THEN\n  $IPO_MODE = #TCP\nENDIF\nPTP P1", "$IPO_MODE = #TCP at line 4"),
    ("PTP XAX\n$IPO_MODE = myMode\nPTP P1", "$IPO_MODE = myMode at line 3 of prog.src: a mode computed"),
])
def test_the_mode_set_on_some_paths_or_computed_is_not_known(tmp_path, body, expected):
    """The conservative rule of $TOOL/$BASE (tests/krl/test_flow_tools.py): a mode set in a
    sibling branch, or in a block that ends before the move while the assignments differ, or
    computed, is not known, and a Cartesian end is not put into axes."""
    with pytest.raises(KrlDataError, match="external-TCP mode") as raised:
        _end(tmp_path, body.replace("PTP P1", "$TOOL = TOOL_DATA[1]\nPTP P1"))
    assert expected in str(raised.value)


def test_a_mode_set_outside_the_routine_may_be_in_force_through_a_call(tmp_path):
    """DEF prog sets $IPO_MODE = #TCP, then calls sub(), whose PTP P1 sets no mode: the mode of
    the caller is in force there (it is the controller's, not the routine's), so P1 is unknown."""
    body = "PTP XAX\n$IPO_MODE = #TCP\nsub()\nEND\nDEF sub( )\n$TOOL = TOOL_DATA[1]\nPTP P1"
    with pytest.raises(KrlDataError, match=r"#TCP at line 3 of prog.src, and neither the move's FDAT"):
        _end(tmp_path, body)


def test_scan_and_optimize_leave_the_move_with_the_reason(tmp_path):
    """PTP P1 after $IPO_MODE = #TCP: scan says end unknown with the reason; optimize writes no
    via point, the row giving the reason: "failed" where it is flagged (the programmer asked for
    it, as for any end that is not known), "skipped" as one of --all-ptp."""
    body = "PTP XAX\n$IPO_MODE = #TCP\n$TOOL = TOOL_DATA[1]\n;@krlopt duration=1.2\nPTP P1"
    _program(tmp_path / "cell", body)
    _program(tmp_path / "plain", body.replace(";@krlopt duration=1.2\n", ""))
    runner = CliRunner()
    scan = json.loads(runner.invoke(cli, ["scan", str(tmp_path / "cell"), "--format", "json"]).stdout)
    (move,) = [m for p in scan["programs"] for m in p["motions"] if m["flagged"]]
    assert not move["end_known"] and "$IPO_MODE = #TCP at line 3 of prog.src" in move["reason"]
    for folder, extra, status in (("cell", [], "failed"), ("plain", ["--all-ptp"], "skipped")):
        out = tmp_path / f"out-{folder}"
        result = runner.invoke(cli, ["optimize", str(tmp_path / folder), "-o", str(out), "--no-progress",
                                     "--format", "json", *extra])
        (row,) = [m for m in json.loads(result.stdout)["moves"] if m["point"] == "P1"]
        assert row["status"] == status and "external-TCP mode" in row["reason"]
        assert "$IPO_MODE = #TCP at line 3 of prog.src" in row["reason"]
        assert (out / "prog.src").read_bytes() == (tmp_path / folder / "prog.src").read_bytes()


def test_the_corpus_external_tcp_move(corpus_dir):
    """Zinkerreka's C2_CicloCompleto: SPTP XPTL1 (line 51) runs with FPTL1 (line 72 of the .dat:
    IPO_FRAME #TCP, BASE_NO 2): its end is external-TCP; SPTP Xp10 (Fp10, #BASE) is not; SPTP
    $NULLFRAME on line 140 follows $IPO_MODE = #TCP on line 133."""
    folder = corpus_dir / "Aleynikovich__Zinkerreka"
    program = parse_program(folder / "KRC__R1__Program__Work__C2_CicloCompleto.src")
    build_tree([folder], programs=[program])  # FHOME is $config.dat's
    by_line = {m.line: m for m in program.motions}
    assert "FPTL1 at line 72 of KRC__R1__Program__Work__C2_CicloCompleto.dat has IPO_FRAME #TCP" in \
        external_tcp(program, by_line[51])
    assert external_tcp(program, by_line[190]) is None
    # SPTP XHOME takes its mode from FHOME, which krlopt's look-up does not find in this tree's
    # $config.dat; the file sets #TCP elsewhere, so the mode is not known (XHOME is an E6AXIS:
    # its axes are known all the same)
    assert "#TCP at line 59 of" in external_tcp(program, by_line[42])
    assert "$IPO_MODE = #TCP at line 133 of" in external_tcp(program, by_line[140])
    assert external_tcp(program, by_line[207]) is None  # after $IPO_MODE = #BASE on line 203
