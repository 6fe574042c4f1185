"""Readers: CSV (',' and ';' with decimal commas) and RSI logs round-trip what was written;
bad input is an error naming file and line (RSI garbage is skipped and counted by default)."""

import numpy as np
import pytest

from krlopt.errors import KrlDataError
from krlopt.measure.read import read_trace
from tests.measure import synthetic

T = np.arange(5) * 0.004
Q = np.arange(30, dtype=float).reshape(5, 6) * 1.5 - 20.0
TAU = np.arange(30, dtype=float).reshape(5, 6) * -7.25 + 3.0


@pytest.mark.parametrize("delimiter", [",", ";"])
def test_csv_round_trip(tmp_path, delimiter):
    path = tmp_path / "trace.csv"
    synthetic.write_csv(path, T, Q, TAU, delimiter=delimiter)
    if delimiter == ";":  # a German spreadsheet: decimal commas
        path.write_text(path.read_text().replace(".", ","))
    trace = read_trace(path)
    assert np.allclose(trace.time_s, T) and np.allclose(trace.q_deg, Q) and np.allclose(trace.tau_nm, TAU)
    assert list(trace.lines) == [2, 3, 4, 5, 6]


def test_csv_columns_in_any_order(tmp_path):
    path = tmp_path / "t.csv"
    cols = ["tau6", "a1", "time_s", "a2", "a3", "a4", "a5", "a6", "tau1", "tau2", "tau3", "tau4", "tau5"]
    path.write_text(",".join(cols) + "\n" + ",".join(str(i) for i in range(13)) + "\n"
                    + ",".join(str(i + 1) for i in range(13)) + "\n")
    trace = read_trace(path)
    assert list(trace.time_s) == [2.0, 3.0]
    assert list(trace.q_deg[0]) == [1, 3, 4, 5, 6, 7]
    assert list(trace.tau_nm[0]) == [8, 9, 10, 11, 12, 0]


def test_rsi_round_trip(tmp_path):
    path = tmp_path / "rsi.log"
    synthetic.write_rsi(path, T, Q, TAU, ipoc0=987654)
    trace = read_trace(path)
    assert np.allclose(trace.time_s, T) and np.allclose(trace.q_deg, Q) and np.allclose(trace.tau_nm, TAU)
    assert trace.skipped == []


def test_rsi_custom_torque_tag(tmp_path):
    path = tmp_path / "rsi.log"
    synthetic.write_rsi(path, T, Q, TAU, torque_tag="GearTorque")
    with pytest.raises(KrlDataError, match="no readable"):
        read_trace(path)  # every line lacks <Torque>: nothing left
    assert np.allclose(read_trace(path, torque_tag="GearTorque").tau_nm, TAU)


def _rsi_lines(n=6):
    return [synthetic.rsi_line(1000 + 4 * k, Q[k % 5], TAU[k % 5]) for k in range(n)]


def test_rsi_garbled_line_skipped_and_counted(tmp_path):
    lines = _rsi_lines()
    lines[2] = lines[2][:40]  # cut off mid-telegram
    lines.insert(4, '<Rob Type="KUKA"><AIPos A1="1" A2="2"/><IPOC>1</IPOC></Rob>')  # no A3.. / no torque
    path = tmp_path / "rsi.log"
    path.write_text("\n".join(lines) + "\n")
    trace = read_trace(path)
    assert trace.skipped == [3, 5]
    assert list(trace.lines) == [1, 2, 4, 6, 7]
    assert np.allclose(trace.time_s, [0.0, 0.004, 0.012, 0.016, 0.020])  # the gap stays visible


def test_rsi_sensor_replies_are_ignored(tmp_path):
    lines = _rsi_lines()
    lines.insert(2, '<Sen Type="ImFree"><EStr>ok</EStr><IPOC>1004</IPOC></Sen>')
    path = tmp_path / "rsi.log"
    path.write_text("\n".join(lines) + "\n")
    trace = read_trace(path, strict=True)
    assert len(trace) == 6 and trace.skipped == []


def test_rsi_garbled_line_strict_names_file_and_line(tmp_path):
    lines = _rsi_lines()
    lines[3] = lines[3].replace("</Rob>", "</Rb>")
    path = tmp_path / "rsi.log"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(KrlDataError) as info:
        read_trace(path, strict=True)
    assert info.value.line == 4 and str(path) in str(info.value)


@pytest.mark.parametrize("kind", ["csv", "rsi"])
@pytest.mark.parametrize("bad_time", [0.004, 0.002])  # repeated, backwards
def test_non_monotonic_time_names_line(tmp_path, kind, bad_time):
    t = T.copy()
    t[3] = bad_time
    path = tmp_path / f"t.{kind}"
    (synthetic.write_csv if kind == "csv" else synthetic.write_rsi)(path, t, Q, TAU)
    with pytest.raises(KrlDataError, match="repeats|backwards") as info:
        read_trace(path)
    assert info.value.line == (5 if kind == "csv" else 4)  # CSV has a header line
    assert info.value.path == str(path)


def test_csv_bad_number_names_line_and_column(tmp_path):
    path = tmp_path / "t.csv"
    synthetic.write_csv(path, T, Q, TAU)
    lines = path.read_text().splitlines()
    fields = lines[3].split(",")
    fields[8] = "n/a"  # tau2
    lines[3] = ",".join(fields)
    path.write_text("\n".join(lines))
    with pytest.raises(KrlDataError, match="tau2") as info:
        read_trace(path)
    assert info.value.line == 4


def test_csv_missing_column(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("time_s,a1,a2,a3,a4,a5,a6,tau1,tau2,tau3,tau4,tau5\n0,1,2,3,4,5,6,7,8,9,10,11\n")
    with pytest.raises(KrlDataError, match="tau6") as info:
        read_trace(path)
    assert info.value.line == 1


def test_missing_file(tmp_path):
    with pytest.raises(KrlDataError, match="cannot read"):
        read_trace(tmp_path / "nope.csv")
