"""Inputs the fuzzer found, kept as regression tests: each is a located krlopt error."""

from __future__ import annotations

import pytest

from krlopt.errors import KrlError
from krlopt.krl.parse import parse_src
from krlopt.krl.source import decode_source


@pytest.mark.parametrize("text, line", [
    (b"&ACCESS RVO1\nDEF)\nEND\n", 2),  # found by test_fuzz_5000: was an IndexError
    (b"DEF\nEND\n", 1),
    (b"GLOBAL DEF\nEND\n", 1),
])
def test_def_without_name(text, line):
    with pytest.raises(KrlError) as exc:
        parse_src(decode_source(text, "x.src"))
    assert exc.value.line == line and "routine name" in str(exc.value) and "x.src" in str(exc.value)
