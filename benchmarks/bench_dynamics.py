"""Time per call of the dynamics for one move of 301 samples: vectorised vs per-sample Pinocchio.

Run: ``python benchmarks/bench_dynamics.py [--repeat 50]``; prints milliseconds per call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from krlopt.robot.dynamics import build_dynamics


def per_call_ms(fn, repeat: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=50)
    parser.add_argument("--samples", type=int, default=301)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    n = args.samples
    q, qd, qdd = rng.uniform(-2, 2, (n, 6)), rng.uniform(-2, 2, (n, 6)), rng.uniform(-5, 5, (n, 6))
    via_dirs = np.zeros((6, n, 6))
    via_dirs[np.arange(6), :, np.arange(6)] = 1.0
    for model in ("rigid", "thesis2023"):
        dyn = build_dynamics(model=model)
        rows = [
            ("torques (numpy, vectorised)", lambda d=dyn: d.torques(q, qd, qdd)),
            ("derivatives (complex step, 18 dirs)", lambda d=dyn: d.derivatives_complex_step(q, qd, qdd)),
            ("jvp (complex step, 6 via dirs)", lambda d=dyn: d.jvp(q, qd, qdd, via_dirs, via_dirs, via_dirs)),
        ]
        if model == "rigid":
            rows += [
                ("torques_reference (pin.rnea loop)", lambda d=dyn: d.torques_reference(q, qd, qdd)),
                ("derivatives_reference (pin loop)", lambda d=dyn: d.derivatives_reference(q, qd, qdd)),
            ]
        for name, fn in rows:
            print(f"{model:10s} {name:40s} {per_call_ms(fn, args.repeat):8.3f} ms  ({n} samples)")


if __name__ == "__main__":
    main()
