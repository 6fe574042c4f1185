"""Small hand-written KRL programs for the robustness tests: one good thesis move and its
broken variants, each a (.src, .dat) pair of bytes (None: the file is absent)."""

from __future__ import annotations

from pathlib import Path

# the thesis move (domain.md section 5), controller degrees
START = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7,E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}"
END = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19,E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}"
GOOD_DECLS = [f"DECL E6AXIS XHOME={START}", f"DECL E6AXIS XP1={END}"]


def src(name: str, flag: str = "duration=1.2", target: str = "XP1", before: str = "XHOME",
        extra: str = "") -> str:
    """``DEF name( )``: PTP to ``before``, then the flagged PTP to ``target`` (line 4)."""
    return f"DEF {name}( )\nPTP {before}\n{extra};@krlopt {flag}\nPTP {target}\nEND\n"


def dat(name: str, decls: list[str]) -> str:
    """``DEFDAT name`` holding ``decls`` from line 2 on."""
    return f"DEFDAT {name}\n" + "".join(d + "\n" for d in decls) + "ENDDAT\n"


def point(name: str, value: str, type_name: str = "E6AXIS") -> str:
    return f"DECL {type_name} {name}={value}"


def write_program(folder: Path, name: str, src_text, dat_text) -> None:
    for suffix, text in ((".src", src_text), (".dat", dat_text)):
        if text is not None:
            data = text.encode() if isinstance(text, str) else text
            (folder / f"{name}{suffix}").write_bytes(data)
