"""Batch throughput on a generated plant (run by hand: python benchmarks/bench_batch.py).

Prints moves per second of ``run_batch`` with --jobs 1 and --jobs 2 (dry run: the numbers
are the computation, not the disk) for both motion models, and the peak memory of this
process and its workers. Goal (issue 14): 500 moves with the controller's motion and --jobs 2
at >= 10 moves/s; #25: robust over the controller variants at >= 8 moves/s.

    python benchmarks/bench_batch.py [programs] [moves per program] [only the last N rows]
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from plant import make_plant  # noqa: E402

from krlopt.batch import run_batch  # noqa: E402
from krlopt.pipeline import Settings  # noqa: E402


def main(programs: int = 100, moves: int = 5, only_last: int = 0) -> None:
    """``only_last``: run only the last that many rows (the robust one is the last)."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "plant"
        n = make_plant(root, programs, moves)
        print(f"plant: {programs} programs, {n} flagged moves")
        runs = [("polynomial", 1, True), ("polynomial", 2, True), ("controller", 1, True),
                ("controller", 2, True), ("controller", 2, False)]
        for motion, jobs, nominal in runs[len(runs) - int(only_last):] if only_last else runs:
            t0 = time.perf_counter()
            settings = Settings(dry_run=True, motion=motion, nominal=nominal)
            batch = run_batch([root], None, settings, n_jobs=jobs, progress=False)
            wall = time.perf_counter() - t0
            s = batch.summary
            mode = "--nominal" if nominal else "--robust "
            print(f"--motion {motion:10s} {mode} --jobs {jobs}: {wall:7.2f} s  {s['moves'] / wall:7.1f} "
                  "moves/s  "
                  f"(optimized {s['optimized']}, unchanged {s['unchanged']}, skipped {s['skipped']}, "
                  f"failed {s['failed']})")
        own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(f"peak memory: this process {own:.0f} MiB, largest worker {kids:.0f} MiB")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
