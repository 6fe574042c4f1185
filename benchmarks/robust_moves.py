"""Every robust move of the generated plant and the samples, one line each (run by hand).

    python benchmarks/robust_moves.py [programs] [moves] [slack] [jobs] [--nominal]

Prints, per flagged move, its status, the saving in the default variant, the smallest saving
over the variants [J] (what the robust search maximises), the worst time change, the via and
the controller motions the search ran, then the totals. The lines are deterministic: diff two
branches' outputs to see what a change to the search does to its results (#25 item 6).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from plant import make_plant  # noqa: E402

from krlopt.batch import run_batch  # noqa: E402
from krlopt.pipeline import Settings  # noqa: E402

SAMPLES = Path(__file__).resolve().parent.parent / "samples"


def _line(m) -> str:
    opt = m.optimizer or {}
    via = "" if m.via is None else " ".join(f"{m.via[f'a{i}']:.3f}" for i in range(1, 7))
    worst = "-" if m.saving_range_j is None else f"{m.saving_range_j[0]:.2f}"
    pct = "-" if m.saving_pct is None else m.saving_pct
    dt = "-" if m.time_change_s is None else m.time_change_s
    return (f"{m.program:18s} {m.line:4d} {m.status:10s} {pct!s:>7} worst {worst:>8} dt {dt!s:>7} "
            f"motions {opt.get('evaluations', '-')!s:>5}  {via}")


def main(programs: int = 10, moves: int = 5, slack: float = 0.0, jobs: int = 2,
         nominal: bool = False) -> None:
    settings = Settings(dry_run=True, slack_s=slack, nominal=nominal,
                        given=frozenset({"slack"}) if slack else frozenset())
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "plant"
        make_plant(root, programs, moves)
        roots = [root, SAMPLES / "kleben_seitenwand", SAMPLES / "palettieren"]
        t0 = time.perf_counter()
        total = optimized = 0
        for r in roots:
            batch = run_batch([r], None, settings, n_jobs=jobs, progress=False)
            for m in sorted(batch.moves, key=lambda m: (m.program, m.line)):
                print(_line(m))
                total += int((m.optimizer or {}).get("evaluations", 0))
                optimized += m.status == "optimized"
        print(f"# {optimized} optimized, {total} motions, {time.perf_counter() - t0:.1f} s wall")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--nominal"]
    main(*(int(a) for a in args[:2]), *(float(a) for a in args[2:3]), *(int(a) for a in args[3:4]),
         nominal="--nominal" in sys.argv)
