"""Speed of one robust optimised move (#25 item 6) beside the nominal one (run by hand).

    python benchmarks/bench_robust.py [repeats]

The thesis move on the controller's motion, 2 % budget, dc-bus energy: the nominal search (the
default variant alone), robust over the old seven-variant list, robust over every member of the
description's variant set (the default) and over every stored variant. Each figure is the
median over ``repeats`` runs of this process' CPU time (the figure to read on a shared
machine), with the motions run per move.
Goal (#25): a robust optimised move <= 300 ms median on a 2-core machine.
"""

from __future__ import annotations

import statistics
import sys
import time

from krlopt.motion.controller import ControllerMotion
from krlopt.motion.variants import motion_variants, stored_variants
from krlopt.optimize.executed import ModelCase, MoveSpec, optimize_executed
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.optimize.test_robust import NAMES
from tests.thesis import END, START


def _cases(names):
    model = ControllerMotion()
    desc = load_robot(None)
    variants = stored_variants(desc) if names == "all" else motion_variants(desc, names)
    return [ModelCase(v.name, build_dynamics(v.desc), model) for v in variants]


def main(repeats: int = 3) -> None:
    runs = (("nominal", ()), ("robust, 7 variants", NAMES), ("robust, the set (default)", None),
            ("robust, every stored variant", "all"))
    for label, names in runs:
        cases = _cases(names)
        times, res = [], None
        for _ in range(repeats):
            t0 = time.process_time()
            res = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(),
                                    cases=cases if len(cases) > 1 else None)
            times.append(time.process_time() - t0)
        print(f"{label:24s} {len(cases)} case(s): {1e3 * statistics.median(times):8.0f} ms CPU median "
              f"({res.evaluations} motions, {res.status.value}, {res.saving_pct:.1f} %)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
