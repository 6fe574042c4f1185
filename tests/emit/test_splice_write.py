"""Splicing into original bytes, atomic writes, names and number formatting."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from krlopt.emit import names, write
from krlopt.emit.splice import Insertion, Patch, apply
from krlopt.errors import KrlError, OutputError
from krlopt.krl.source import decode_source


def test_apply_copies_everything_else_verbatim_cp1252():
    raw = "; Grüße aus der Halle\r\nPTP XP1\r\n; Maß\r\nEND".encode("cp1252")
    source = decode_source(raw)
    assert source.encoding == "cp1252"
    at = source.text.index("; Maß")
    out = apply(source, [Insertion(at, "PTP XVia C_DIS\r\n")])
    assert out == raw.replace(b"; Ma\xdf", b"PTP XVia C_DIS\r\n; Ma\xdf")


def test_apply_patch_and_order():
    source = decode_source(b"A1 1.0,A2 2.0")
    out = apply(source, [Patch(3, 6, b"5.5"), Insertion(0, "x"), Insertion(0, "y")])
    assert out == b"xyA1 5.5,A2 2.0"
    with pytest.raises(KrlError):
        apply(source, [Patch(0, 5, b""), Patch(3, 6, b"")])


def test_apply_keeps_utf8_bom():
    raw = b"\xef\xbb\xbfDEF a( )\nEND\n"
    source = decode_source(raw)
    out = apply(source, [Insertion(source.text.index("END"), "PTP XP1\n")])
    assert out == b"\xef\xbb\xbfDEF a( )\nPTP XP1\nEND\n"


@settings(max_examples=60, deadline=None)
@given(st.text(alphabet="abcÄö\r\n ;{}", max_size=40), st.data())
def test_apply_removing_the_insertions_gives_the_input(text, data):
    raw = text.encode("utf-8")
    source = decode_source(raw, encoding="utf-8")
    offsets = sorted(data.draw(st.lists(st.integers(0, len(source.text)), max_size=4)))
    out = apply(source, [Insertion(o, "<ins>") for o in offsets])
    assert out.replace(b"<ins>", b"") == raw
    assert out.count(b"<ins>") == len(offsets)


def test_write_atomic_creates_parents(tmp_path):
    target = tmp_path / "a" / "b" / "p.src"
    write.write_atomic(target, b"DEF p( )\r\nEND")
    assert target.read_bytes() == b"DEF p( )\r\nEND"
    assert [p.name for p in target.parent.iterdir()] == ["p.src"]


@pytest.mark.parametrize("broken", ["replace", "fsync"])
def test_write_atomic_failure_leaves_old_file_and_no_temp(tmp_path, monkeypatch, broken):
    target = tmp_path / "p.dat"
    target.write_bytes(b"old contents")

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, broken, fail)
    with pytest.raises(OutputError, match="No space left"):
        write.write_atomic(target, b"new contents" * 1000)
    assert target.read_bytes() == b"old contents"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.dat"]


def test_write_atomic_interrupted_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "new.src"
    with pytest.raises(TypeError):
        write.write_atomic(target, "not bytes")  # fails inside the write
    assert list(tmp_path.iterdir()) == []


def test_copy_file_atomic_bytes_and_mtime(tmp_path):
    src = tmp_path / "in" / "$config.dat"
    src.parent.mkdir()
    src.write_bytes(bytes(range(256)))
    os.utime(src, ns=(1_600_000_000_000_000_000, 1_600_000_000_000_000_000))
    dst = tmp_path / "out" / "x" / "$config.dat"
    write.copy_file_atomic(src, dst)
    assert dst.read_bytes() == bytes(range(256))
    assert dst.stat().st_mtime_ns == src.stat().st_mtime_ns
    with pytest.raises(OutputError):
        write.copy_file_atomic(tmp_path / "missing", dst)


def test_unique_via_name_collisions_case_insensitive():
    assert names.unique_via_name(set()) == "ViaJustOptUp"
    assert names.unique_via_name(names.words("DECL E6AXIS xviajustoptup={A1 0}")) == "ViaJustOptUp2"
    taken = names.words(";FOLD PTP ViaJustOptUp", "FVIAJUSTOPTUP2", "ViaJustOptUp3")
    assert names.unique_via_name(taken) == "ViaJustOptUp4"


def test_unique_via_name_stays_within_24_characters():
    base = "AVeryLongViaPointNameForKrl"  # 27 characters
    taken: set[str] = set()
    for _ in range(12):
        name = names.unique_via_name(taken, base)
        assert len("X" + name) <= 24
        assert name.upper() not in taken
        taken |= {name.upper(), "X" + name.upper()}
    assert len(taken) == 24


def test_next_pdat_number():
    assert names.next_pdat_number(set()) == 1
    assert names.next_pdat_number(names.words("PPDAT1 PPDAT7 pdat12 PDEFAULT CPDAT30 PPDATX")) == 13


@given(st.floats(-400, 400, allow_nan=False))
def test_format_real_is_the_float32_value(value):
    text = names.format_real(value)
    assert "e" not in text.lower() and "." in text
    if abs(value) >= 5e-7:
        assert np.float32(float(text)) == np.float32(value)
    assert names.format_real(float(text)) == text  # rounding twice changes nothing


def test_format_real_examples():
    assert [names.format_real(v) for v in (-25.0007, -96.0711, 5, -0.0, 1e-14)] == [
        "-25.0007", "-96.0711", "5.0", "0.0", "0.0"]


def test_written_files_get_ordinary_permissions(tmp_path):
    """Not mkstemp's 0600: a new file gets 0666 less the umask, a replaced one keeps its mode."""
    import os
    import stat

    from krlopt.emit.write import write_atomic

    umask = os.umask(0o022)
    try:
        write_atomic(tmp_path / "new.src", b"DEF new( )\nEND\n")
        assert stat.S_IMODE((tmp_path / "new.src").stat().st_mode) == 0o644
        (tmp_path / "old.src").write_bytes(b"x")
        os.chmod(tmp_path / "old.src", 0o640)
        write_atomic(tmp_path / "old.src", b"y")
        assert stat.S_IMODE((tmp_path / "old.src").stat().st_mode) == 0o640
    finally:
        os.umask(umask)
