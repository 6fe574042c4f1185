"""Generate a synthetic plant of KRL programs for the batch benchmarks and scale tests.

Each program is hand-written KRL (no inline forms) with E6AXIS points drawn at random (fixed
seed) from a comfortable part of the KR 210 R2700-2 work space and ``moves`` flagged PTP moves.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

LOW = np.array([-120.0, -110.0, 60.0, -90.0, -90.0, -120.0])
HIGH = np.array([120.0, -60.0, 120.0, 90.0, 90.0, 120.0])


def _axis(name: str, axes) -> str:
    body = ",".join(f"A{i + 1} {a:.4f}" for i, a in enumerate(axes))
    return f"DECL E6AXIS X{name}={{{body},E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}}"


def make_plant(root: Path, programs: int = 100, moves: int = 5, seed: int = 2023) -> int:
    """Write ``programs`` .src/.dat pairs below ``root``; returns the number of flagged moves."""
    rng = np.random.default_rng(seed)
    for p in range(programs):
        name = f"Cell{p:04d}"
        cell = root / f"robot{p // 10:03d}" / "KRC" / "R1" / "Program"
        cell.mkdir(parents=True, exist_ok=True)
        points = LOW + (HIGH - LOW) * rng.random((moves + 1, 6))
        src = [f"DEF {name}( )", "  PTP XP0"]
        for k in range(1, moves + 1):
            src += ["  ;@krlopt", f"  PTP XP{k}"]
        src += ["END", ""]
        dat = [f"DEFDAT {name}"] + [_axis(f"P{k}", points[k]) for k in range(moves + 1)] + ["ENDDAT", ""]
        (cell / f"{name}.src").write_text("\r\n".join(src), encoding="ascii", newline="")
        (cell / f"{name}.dat").write_text("\r\n".join(dat), encoding="ascii", newline="")
    return programs * moves


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "plant")
    print(f"{make_plant(target)} flagged moves written below {target}")
