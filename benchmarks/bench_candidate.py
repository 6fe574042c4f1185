"""CPU per controller motion run and per candidate in all variants (#25 item 6, run by hand).

    python benchmarks/bench_candidate.py [candidates] [repeats]

The thesis move, ``candidates`` via points drawn (fixed seed) in the search's via box, each
run as the robust search runs one candidate on its search grid (8 ms): every member of the
description's variant set in turn, sharing what they share (``run_and_evaluate_shared``, one
memo per candidate), then its energy and worst margins. Prints, per variant and in all, the
median CPU time of this process [ms] per motion and per candidate, once with the compiled
runs and once through the numpy path they replace (``controller._COMPILED = False``: the blend,
switch-time and acceleration passes in numpy; the dynamics' and the grid's compiled calls stay):
the same motions, so the ratio is the compiled passes' own gain. Against ``main``, pair whole
processes of ``bench_robust.py``.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

import krlopt.motion.controller as controller  # noqa: E402
from krlopt.motion.controller import ControllerMotion  # noqa: E402
from krlopt.motion.variants import motion_variants  # noqa: E402
from krlopt.optimize.evaluate import motion_energy, run_and_evaluate_shared  # noqa: E402
from krlopt.optimize.executed import MoveSpec, via_box  # noqa: E402
from krlopt.optimize.limits import standard_limits, worst_margins  # noqa: E402
from krlopt.robot.description import load_robot  # noqa: E402
from krlopt.robot.dynamics import build_dynamics  # noqa: E402
from tests.thesis import END, START  # noqa: E402

STEP = 0.008  # the search's grid (2 x the 4 ms step)


def _candidates(desc, count: int):
    mid, lo, hi = via_box(desc, START, END)
    rng = np.random.default_rng(1)
    return [MoveSpec().rewritten(0.5 * (mid + lo + rng.random(6) * (hi - lo)), END) for _ in range(count)]


def _pass(cases, limits, candidates):
    """CPU [s] of one pass: per variant (runs and evaluations) and the whole."""
    spent = [0.0] * len(cases)
    start = time.process_time()
    for segments in candidates:
        memo = {}
        for k, (dyn, motion) in enumerate(cases):
            t0 = time.process_time()
            ev = run_and_evaluate_shared(dyn, motion, START, segments, memo, None, STEP)
            motion_energy(ev, "dc-bus")
            worst_margins(ev, limits)
            spent[k] += time.process_time() - t0
    return spent, time.process_time() - start


def main(count: int = 40, repeats: int = 7) -> None:
    desc = load_robot(None)
    variants = motion_variants(desc)
    cases = [(build_dynamics(v.desc), ControllerMotion()) for v in variants]
    limits = standard_limits(desc)
    candidates = _candidates(desc, count)
    print(f"thesis move, {count} candidates x {len(cases)} variants, {1e3 * STEP:.0f} ms grid, "
          f"median of {repeats} passes (process CPU time)")
    for compiled in (True, False):
        controller._COMPILED = compiled
        _pass(cases, limits, candidates)  # warm-up: compilation, caches
        passes = [_pass(cases, limits, candidates) for _ in range(repeats)]
        whole = statistics.median(p[1] for p in passes) / count * 1e3
        label = "compiled" if compiled else "numpy path (_COMPILED = False)"
        print(f"{label}: {whole:.2f} ms per candidate in all variants, "
              f"{whole / len(cases):.3f} ms per motion (run + evaluation)")
        for k, v in enumerate(variants):
            ms = statistics.median(p[0][k] for p in passes) / count * 1e3
            print(f"  {v.name:<20} {ms:6.3f} ms")
    controller._COMPILED = True


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
