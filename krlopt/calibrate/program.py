"""The PTP motions of a program as it runs, grouped into runs that end in an exact stop.

Targets, VEL, ACC, blends, tool and load come from the flow analysis
(:func:`krlopt.jointspace.resolve_end`, :func:`~krlopt.jointspace.written_timing`), as
``measure --program`` and ``optimize`` read them; krlopt's own via points are motions like any
other (their PDAT's VEL/ACC/blend). The program is taken to run its motions once, top to bottom.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import KrlDataError
from ..motion.base import PtpSegment


@dataclass(frozen=True)
class Run:
    """Motions from one rest to the next: start [deg] (None: where the robot stands), the PTP
    segments, the tool frame and the load they move with, and the lines of their statements."""

    start: np.ndarray | None
    segments: tuple[PtpSegment, ...]
    tool: object
    load: object
    lines: tuple[int, ...]
    program: str

    @property
    def blended(self) -> bool:
        return len(self.segments) > 1

    @property
    def label(self) -> str:
        return f"{self.program}:{'+'.join(map(str, self.lines))}"


def program_runs(src, desc, root=None) -> list[Run]:
    """The runs of the program ``src`` (its PTP motions in statement order; LIN/CIRC are an error:
    the controller model plans PTP only). The first run's start is left open (None)."""
    from ..jointspace import resolve_end, written_timing
    from ..krl.config import load_config
    from ..krl.discover import backup_root, find_config
    from ..krl.parse import parse_program
    from ..krl.tree import trees_by_src

    src = Path(src)
    root = Path(root) if root is not None else backup_root(src)
    program = parse_program(src)
    tree = trees_by_src([root], programs=[program]).get(src.resolve())
    config_path = find_config(src, [root]) or (tree.config_for(src) if tree is not None else None)
    config = load_config(config_path) if config_path is not None else None
    runs, segments, lines = [], [], []
    start = None
    context = None
    for motion in program.motions:
        if not motion.is_ptp:
            raise KrlDataError(f"{motion.kind} motion: calibrate fits programs of PTP motions only",
                               src, motion.line)
        end, ctx = resolve_end(desc, program, motion, config)
        vel, acc, approx = written_timing(program, motion)
        context = context or ctx
        segments.append(PtpSegment(np.asarray(end.axes, float), vel, acc, approx))
        lines.append(motion.line)
        if not approx.blends:
            runs.append(Run(start, tuple(segments), context.tool, context.load, tuple(lines), src.stem))
            start, segments, lines, context = segments[-1].target_deg, [], [], None
    if segments:  # a program ending in a blend: the controller stops at its last target
        runs.append(Run(start, tuple(segments), context.tool, context.load, tuple(lines), src.stem))
    if not runs:
        raise KrlDataError("no PTP motion in the program", src)
    return runs
