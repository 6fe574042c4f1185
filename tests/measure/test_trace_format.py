"""KUKA.Trace files (domain.md section 10): the writer's bytes, the reader on them and on damage.

The motion is an analytic quintic (numpy only); what the reader gives back is checked against
it, and the header's bytes against the format (DIAEXTENDED, Latin-1 degree sign, keys)."""

from __future__ import annotations

import numpy as np
import pytest

from krlopt.errors import KrlDataError
from krlopt.measure.trace import (
    RAD_FACTOR,
    MotionInfo,
    is_diadem_header,
    read_module,
    read_trace,
    robot_type_mismatch,
)
from krlopt.measure.trace_writer import write_trace
from krlopt.robot.description import load_robot

RATIO = np.array([-7 / 1798, -17 / 4576, 3 / 754, -55 / 10387, -483 / 91834, 49400 / 6485103])


def quintic(t, start, end, t0, duration):
    u = np.clip((t - t0) / duration, 0.0, 1.0)[:, None]
    return start + (end - start) * (10 * u**3 - 15 * u**4 + 6 * u**5)


def motion():
    t = np.arange(0.0, 3.0, 0.001)
    start = np.array([0.0, -90.0, 90.0, 0.0, 10.0, 0.0])
    end = np.array([-40.0, -70.0, 100.0, 30.0, -20.0, 90.0])
    q = quintic(t, start, end, 0.5, 1.2)
    tau = np.full_like(q, np.nan)
    tau[:, 0] = 300.0 * np.sin(3 * t)
    tau[:, 1] = -1500.0 + 10 * t
    events = [MotionInfo(0.47, "START", "PTP", "MAIN", "MAIN", 17, "XP1", end_time_s=1.65,
                         velocities_pct=(100.0,) * 6, accelerations_pct=(50.0,) * 6, blending="NONE"),
              MotionInfo(1.72, "END", "PTP", "MAIN", "MAIN", 17, "XP1")]
    return t, q, tau, events


@pytest.fixture
def recording(tmp_path):
    t, q, tau, events = motion()
    files = write_trace(tmp_path / "rec", t, q, tau, events, gear_ratio=RATIO)
    return tmp_path, files, (t, q, tau, events)


def test_header_bytes_follow_the_format(recording):
    folder, _, _ = recording
    data = (folder / "rec_KRCIpo.dat").read_bytes()
    assert data.startswith(b"DIAEXTENDED")
    assert b"\r\n" in data and b"202,\xb0\r\n" in data  # CRLF, Latin-1 degree sign
    for key in (b"#BEGINGLOBALHEADER", b"102,", b"104,", b"105,", b"210,IMPLIZIT", b"210,EXPLIZIT",
                b"211,rec_KRCIpo.r64", b"213,BLOCK", b"214,REAL64", b"241,57.29578", b"241,0.012"):
        assert key in data
    module = read_module(folder / "rec_KRCIpo.dat")
    explicit = len(module.channels)
    assert (folder / "rec_KRCIpo.r64").stat().st_size == module.samples * explicit * 8
    # stored in rad: the raw first value of A2 is -90 deg / 57.29578
    raw = np.frombuffer((folder / "rec_KRCIpo.r64").read_bytes(), "<f8")
    assert raw[1] == pytest.approx(-90.0 / RAD_FACTOR)
    assert "#BEGINMOTIONINFO" in (folder / "rec_PROG.TXT").read_text("latin-1")


def test_round_trip_on_the_drive_grid(recording):
    folder, files, (t, q, tau, events) = recording
    for given in (folder / "rec", folder / "rec_PROG.TXT", folder / "rec_NextGenDrive#3.r64",
                  folder / "rec_KRCIpo.dat"):
        rec = read_trace(given, gear_ratio=RATIO)
        assert rec.step_s == pytest.approx(0.004)
        assert rec.sources == [f"NextGenDrive#{j}" for j in range(1, 7)]
        expected = np.column_stack([np.interp(rec.t, t, q[:, j]) for j in range(6)])
        np.testing.assert_allclose(rec.q_deg, expected, atol=1e-9)
        assert rec.torque_axes == [1, 2]
        assert np.isnan(rec.tau_nm[:, 2:]).all()
        # torques were written at 12 ms and interpolated: within the sine's curvature over 12 ms
        np.testing.assert_allclose(rec.tau_nm[:, 0], 300 * np.sin(3 * rec.t), atol=0.06)
        assert rec.robot_type == "#KR210R2700_2 C4 FLR"
    start = rec.motion_info[0]
    assert (start.module, start.line, start.point_name, start.signal) == ("MAIN", 17, "XP1", "START")
    assert start.planned_duration_s == pytest.approx(1.18)
    assert start.accelerations_pct == (50.0,) * 6


def test_without_drives_the_interpolator_gives_12_ms(tmp_path):
    t, q, tau, events = motion()
    write_trace(tmp_path / "r", t, q, None, events, drives=(), crlf=False)
    rec = read_trace(tmp_path / "r")
    assert rec.step_s == pytest.approx(0.012)
    assert rec.torque_axes == []
    assert rec.sources == ["KRCIpo"] * 6


def test_some_drives_other_order_extra_channels(tmp_path):
    t, q, tau, events = motion()
    order = ["GearTorq_Act2", "Override", "AxisPos_Act6", "AxisPos_Act1"]
    write_trace(tmp_path / "r", t, q, tau, events, drives=(2, 5), gear_ratio=RATIO, channel_order=order,
                extra_channels={"Override": ("%", np.full(len(t), 80.0)),
                                "CartVel_Act": ("mm/s", np.zeros(len(t)))})
    rec = read_trace(tmp_path / "r", gear_ratio=RATIO)
    assert rec.sources[1] == "NextGenDrive#2" and rec.sources[0] == "KRCIpo"
    expected = np.column_stack([np.interp(rec.t, t, q[:, j]) for j in range(6)])
    np.testing.assert_allclose(rec.q_deg[:, [1, 4]], expected[:, [1, 4]], atol=1e-9)
    # the others are linear between 12 ms samples of a smooth motion
    np.testing.assert_allclose(rec.q_deg, expected, atol=0.02)
    assert rec.override_pct == pytest.approx(80.0)
    assert rec.override_at(1.0) == pytest.approx(80.0)


def test_a_wrong_gear_ratio_falls_back_to_the_interpolator(tmp_path):
    t, q, tau, events = motion()
    write_trace(tmp_path / "r", t, q, tau, events, gear_ratio=RATIO)
    rec = read_trace(tmp_path / "r", gear_ratio=RATIO * 2)
    assert rec.sources == ["KRCIpo"] * 6
    assert any("gear ratio" in w for w in rec.warnings)


def test_a_krl_dat_is_not_a_diadem_header(tmp_path):
    krl = tmp_path / "prog.dat"
    krl.write_text("&ACCESS RVP\nDEFDAT prog\nENDDAT\n")
    assert not is_diadem_header(krl)
    with pytest.raises(KrlDataError, match="not a DIAdem header"):
        read_module(krl)


def damaged(tmp_path, **kwargs):
    t, q, tau, events = motion()
    write_trace(tmp_path / "r", t, q, tau, events, gear_ratio=RATIO, **kwargs)
    return tmp_path / "r"


def test_missing_r64_names_the_file(tmp_path):
    prefix = damaged(tmp_path)
    (tmp_path / "r_KRCIpo.r64").unlink()
    with pytest.raises(KrlDataError, match=r"r_KRCIpo.dat.*data file r_KRCIpo.r64 .*missing"):
        read_trace(prefix, gear_ratio=RATIO)


def test_short_r64(tmp_path):
    prefix = damaged(tmp_path)
    path = tmp_path / "r_NextGenDrive#4.r64"
    path.write_bytes(path.read_bytes()[:-80])
    with pytest.raises(KrlDataError, match=r"r_NextGenDrive#4.r64.*short .r64"):
        read_trace(prefix, gear_ratio=RATIO)


def test_missing_channel_key(tmp_path):
    prefix = damaged(tmp_path, drop_keys={"AxisPos_Act3": (211,)})
    with pytest.raises(KrlDataError, match=r"r_KRCIpo.dat.*'AxisPos_Act3': key 211"):
        read_trace(prefix, gear_ratio=RATIO)


def test_inconsistent_sample_counts(tmp_path):
    prefix = damaged(tmp_path)
    path = tmp_path / "r_KRCIpo.dat"
    text = path.read_bytes().decode("latin-1")
    first = text.index("220,")
    end = text.index("\r\n", first)
    path.write_bytes((text[:first] + "220,7" + text[end:]).encode("latin-1"))
    with pytest.raises(KrlDataError, match="r_KRCIpo.dat.*inconsistent sample counts"):
        read_trace(prefix, gear_ratio=RATIO)


def test_no_axis_positions(tmp_path):
    prefix = damaged(tmp_path, drives=())
    path = tmp_path / "r_KRCIpo.dat"
    path.write_bytes(path.read_bytes().replace(b"AxisPos_Act5", b"Something5"))
    with pytest.raises(KrlDataError, match="AxisPos_Act5 missing"):
        read_trace(prefix)


def test_robot_type_check(recording):
    folder, _, _ = recording
    rec = read_trace(folder / "rec", gear_ratio=RATIO)
    desc = load_robot()
    assert robot_type_mismatch(rec, desc) is None
    rec.robot_type = "#KR3R540 C4SR"
    assert "KR3R540" in robot_type_mismatch(rec, desc)


def test_two_recordings_in_one_folder_keep_apart(tmp_path):
    t, q, tau, events = motion()
    write_trace(tmp_path / "rec", t, q, tau, events, gear_ratio=RATIO)
    write_trace(tmp_path / "rec_2", t, q + 1.0, None, events, gear_ratio=RATIO, drives=())
    one, two = read_trace(tmp_path / "rec", gear_ratio=RATIO), read_trace(tmp_path / "rec_2_PROG.TXT")
    assert one.torque_axes == [1, 2] and two.torque_axes == []
    assert all("rec_2" not in f for f in one.files)
    assert two.q_deg[0, 1] == pytest.approx(-89.0)


def test_german_names_a_time_channel_in_ms_and_utf8(tmp_path):
    t, q, tau, events = motion()
    write_trace(tmp_path / "r", t, q, tau, events, drives=())
    path = tmp_path / "r_KRCIpo.dat"
    text = path.read_bytes().decode("latin-1")
    text = text.replace("AxisPos_Act", "Achsposition_Ist_A").replace("GearTorq_Act", "Getriebemoment_Ist_A")
    text = text.replace("202,s\r\n", "202,ms\r\n").replace("241,0.012\r\n", "241,12.0\r\n")
    path.write_bytes(text.encode("utf-8"))  # the degree sign as two bytes
    rec = read_trace(tmp_path / "r")
    assert rec.step_s == pytest.approx(0.012)
    assert rec.torque_axes == [1, 2]
    expected = np.column_stack([np.interp(rec.t, t, q[:, j]) for j in range(6)])
    np.testing.assert_allclose(rec.q_deg, expected, atol=1e-9)


def test_a_longer_r64_is_read_as_far_as_the_header_says_with_a_warning(tmp_path):
    prefix = damaged(tmp_path)
    path = tmp_path / "r_KRCIpo.r64"
    path.write_bytes(path.read_bytes() + b"\0" * 64)
    rec = read_trace(prefix, gear_ratio=RATIO)
    assert any("64 bytes more" in w and "r_KRCIpo.r64" in w for w in rec.warnings)
