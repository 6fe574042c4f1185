"""External axes of a via point: where the original PTP move has them at half time."""

from __future__ import annotations

import re

import pytest

from krlopt.emit import plan_via_point
from krlopt.krl.parse import parse_program

VIA = (-25.0, -96.0, 98.0, 10.0, -47.0, -10.0)


def _edit(tmp_path, start_e: str, target_e: str):
    (tmp_path / "T.src").write_text("DEF T( )\n  PTP XA\n  ;@krlopt\n  PTP XB\nEND\n", encoding="ascii")
    (tmp_path / "T.dat").write_text(
        "DEFDAT T\n"
        f"DECL E6AXIS XA={{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7{start_e}}}\n"
        f"DECL E6AXIS XB={{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19{target_e}}}\n"
        "ENDDAT\n", encoding="ascii")
    program = parse_program(tmp_path / "T.src", tmp_path / "T.dat")
    motion = next(m for m in program.motions if m.flag is not None)
    dat = plan_via_point(program, motion, VIA).dat_bytes.decode()
    line = next(ln for ln in dat.splitlines() if "XViaJustOptUp=" in ln)
    return {k: float(v) for k, v in re.findall(r"(E\d) (-?[\d.]+)", line)}


def test_midpoint_when_start_and_target_give_them(tmp_path):
    e = _edit(tmp_path, ",E1 1500.0,E2 0.0", ",E1 500.0,E2 10.0")
    assert e == pytest.approx({"E1": 1000.0, "E2": 5.0})


def test_a_target_without_external_axes_keeps_the_start_values(tmp_path):
    """The track must not be driven to 0 when the target leaves E1 out (it then stays put)."""
    assert _edit(tmp_path, ",E1 1500.0", "") == {"E1": 1500.0}


def test_no_external_axes_anywhere_writes_none(tmp_path):
    assert _edit(tmp_path, "", "") == {}
