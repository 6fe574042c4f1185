"""Encodings, newline styles and final newlines round trip byte-exact."""

import pytest

from krlopt.errors import KrlEncodingError
from krlopt.krl.parse import parse_program
from krlopt.krl.source import read_source

PROG = "DEF demo( )\n  ; Größe prüfen\n  PTP XP1\nEND\n"


@pytest.mark.parametrize(
    "raw, encoding, newline, mixed, final, bom",
    [
        (PROG.encode("utf-8"), "utf-8", "\n", False, True, False),
        (b"\xef\xbb\xbf" + PROG.encode("utf-8"), "utf-8-sig", "\n", False, True, True),
        (PROG.encode("cp1252"), "cp1252", "\n", False, True, False),
        (PROG.replace("\n", "\r\n").encode("cp1252"), "cp1252", "\r\n", False, True, False),
        (b"DEF a( )\r\nPTP XP1\nEND\r\n", "ascii", "\r\n", True, True, False),
        (b"DEF a( )\nPTP XP1\nEND", "ascii", "\n", False, False, False),
        ("DEF a( )\n; Przesunięcie łącznika\nPTP XP1\nEND\n".encode("cp1250"),
         "cp1250", "\n", False, True, False),
    ],
)
def test_detection_and_round_trip(tmp_path, raw, encoding, newline, mixed, final, bom):
    path = tmp_path / "demo.SRC"
    path.write_bytes(raw)
    src = read_source(path)
    assert (src.encoding, src.newline, src.mixed_newlines, src.final_newline, src.bom) == (
        encoding, newline, mixed, final, bom)
    assert (b"\xef\xbb\xbf" if src.bom else b"") + src.encode(src.text) == raw
    program = parse_program(path)
    motion = program.motions[0]
    assert raw[src.byte_offset(motion.statement.start):src.byte_offset(motion.statement.end)] == b"PTP XP1"


def test_encoding_override(tmp_path):
    path = tmp_path / "a.src"
    path.write_bytes("DEF a( )\n; é\nEND\n".encode("latin-1"))
    assert read_source(path, encoding="latin-1").text.count("é") == 1


def test_binary_and_missing_files_raise_with_path(tmp_path):
    path = tmp_path / "bin.src"
    path.write_bytes(b"DEF a()\n\x00\x01\x02")
    with pytest.raises(KrlEncodingError) as info:
        read_source(path)
    assert info.value.path == path and info.value.line == 2
    with pytest.raises(KrlEncodingError):
        read_source(tmp_path / "missing.src")


def test_src_dat_pairing_is_case_insensitive(tmp_path):
    (tmp_path / "Prog.SRC").write_text("DEF Prog( )\nPTP XP1\nEND\n")
    (tmp_path / "prog.dat").write_text(
        "DEFDAT PROG\nDECL E6AXIS XP1={A1 1,A2 -90,A3 90,A4 0,A5 0,A6 0}\nENDDAT\n")
    program = parse_program(tmp_path / "Prog.SRC")
    assert program.dat is not None and program.find_point("xp1").value.number("A1") == 1.0
