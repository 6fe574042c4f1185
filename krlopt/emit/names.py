"""Names krlopt gives the data it adds: unique, case-insensitive, within KRL's 24 characters."""

from __future__ import annotations

import re
from collections.abc import Iterable

import numpy as np

VIA_BASE = "ViaJustOptUp"
NAME_LIMIT = 24  # KRL names, including the ``X``/``F`` prefix of the point's data
_WORD = re.compile(r"[A-Za-z_$][A-Za-z0-9_$]*")
_PDAT = re.compile(r"^P?PDAT(\d+)$", re.IGNORECASE)


def words(*texts: str) -> set[str]:
    """Every identifier-like word in ``texts``, upper-cased (declarations, fold names, uses)."""
    found: set[str] = set()
    for text in texts:
        found.update(w.upper() for w in _WORD.findall(text))
    return found


def unique_via_name(taken: Iterable[str], base: str = VIA_BASE) -> str:
    """``base``, ``base2``, ``base3``, ... : the first whose ``X``/``F`` data names are all free.

    ``taken`` holds upper-case words. The base is shortened when ``X<base><n>`` would exceed 24.
    """
    taken = set(taken)
    n = 1
    while True:
        suffix = "" if n == 1 else str(n)
        stem = base[: NAME_LIMIT - 1 - len(suffix)]
        name = stem + suffix
        if not {name.upper(), "X" + name.upper(), "F" + name.upper()} & taken:
            return name
        n += 1


def next_pdat_number(taken: Iterable[str]) -> int:
    """One more than the highest ``PDATn``/``PPDATn`` among ``taken`` (1 when there is none)."""
    numbers = [int(m.group(1)) for w in taken if (m := _PDAT.match(w))]
    return max(numbers, default=0) + 1


def format_real(value: float) -> str:
    """A KRL REAL as the controller stores it: rounded to 32-bit float, shortest exact digits.

    ``-25.0007`` -> ``"-25.0007"``, ``5`` -> ``"5.0"``; ``float(format_real(v))`` is what is written.
    """
    if not np.isfinite(value):
        raise ValueError(f"not a finite number: {value}")
    if abs(value) < 5e-7:  # below the last digit the pendant shows; avoids "1E-14"-like noise
        return "0.0"
    text = np.format_float_positional(np.float32(value), unique=True, trim="0")
    return "0.0" if text in ("-0.0", "0.0") else text
