"""The review re-simulates each move at the VEL, tool and load the pipeline used; a file that does
not parse is reported (file, line, column), not silently replaced by VEL 100 % and no tool."""

from __future__ import annotations

from pathlib import Path

import pytest

from krlopt.batch import run_batch
from krlopt.pipeline import Settings
from krlopt.report.review import _program_contexts, collect_review

SRC = b"DEF Thesis( )\r\nPTP XHOME\r\nPTP XSTART\r\n$VEL_AXIS[1]=80\r\n;@krlopt\r\nPTP XHOME\r\nEND\r\n"
DAT = (b"DEFDAT Thesis\r\n"
       b"DECL E6AXIS XSTART={A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7,E1 0,E2 0}\r\n"
       b"DECL E6AXIS XHOME={A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19,E1 0,E2 0}\r\n"
       b"ENDDAT\r\n")
BAD_CONFIG = (b"DEFDAT  $CONFIG\r\nDECL FRAME TOOL_DATA[16]\r\n"
              b"TOOL_DATA[1]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0\r\nENDDAT\r\n")  # no closing brace


def program_tree(root: Path, config: bytes | None) -> Path:
    root.mkdir()
    (root / "Thesis.src").write_bytes(SRC)
    (root / "Thesis.dat").write_bytes(DAT)
    if config is not None:
        (root / "$config.dat").write_bytes(config)
    return root


@pytest.fixture(scope="module")
def broken_config(tmp_path_factory):
    base = tmp_path_factory.mktemp("ctx")
    orig, out = program_tree(base / "in", BAD_CONFIG), base / "out"
    batch = run_batch([orig], out, Settings(), n_jobs=1, progress=False)
    (move,) = batch.moves
    assert move.status == "optimized"
    return orig, out, move


def test_a_config_that_does_not_parse_is_reported_and_vel_is_still_the_programs(broken_config):
    orig, out, opt = broken_config
    data = collect_review(orig, out, Settings(), tradeoff=())
    (move,) = data.moves
    # VEL 80 % as the program sets it: the re-simulation agrees with the pipeline
    assert not [n for n in move.notes if "differs from the pipeline" in n], move.notes
    assert move.energy_after_j == pytest.approx(opt.energy_optimized_j, abs=0.05)
    (error,) = [e for e in data.failed if "config" in str(e["file"])]
    assert error["file"] == "$config.dat" and error["line"] == 3 and error["column"]
    assert any("$config.dat" in n and "tool" in n for n in move.notes), move.notes


def test_a_program_that_does_not_parse_marks_its_moves(tmp_path):
    from krlopt.batch import collect_inputs, program_jobs

    root = program_tree(tmp_path / "p", None)
    (root / "Thesis.dat").write_bytes(DAT.replace(b"E2 0}\r\nENDDAT", b"E2 0\r\nENDDAT"))
    (job,) = program_jobs(collect_inputs([root], []), [root], None)
    contexts, errors = _program_contexts(job)
    assert contexts is None
    (error,) = errors
    assert error["file"].endswith("Thesis.dat") and error["line"] == 3 and error["column"]
