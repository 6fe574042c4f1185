"""Run ``process_program`` over many programs: in this process, worker processes or Dask.

The results come back in the order of the jobs whatever the job count or scheduler, so
reports and output bytes do not depend on how the batch was run.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor

from .errors import KrlError
from .pipeline import ProgramJob, ProgramOutcome, Settings, process_program


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def progress_bar(total: int, enabled: bool, unit: str = "program", desc: str | None = None):
    """A tqdm bar on stderr for work longer than a few seconds, on a terminal only (a log
    file or a pipe gets no carriage-return noise)."""
    from tqdm import tqdm

    interactive = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, delay=3.0,
                disable=not (enabled and interactive), leave=False, dynamic_ncols=True)


_progress = progress_bar


def warm_up_worker() -> None:
    """Per worker process: build the grammars, load the compiled dynamics kernel and the default
    robot model once, so the first program of each worker does not pay for them."""
    try:
        from .krl.grammar import parser
        from .robot.dynamics import build_dynamics
        from .robot.fast_rnea import warm_up

        parser("krl_src.lark")
        parser("krl_dat.lark")
        warm_up()
        build_dynamics()
    except Exception:  # pragma: no cover - warming up is an optimisation only
        pass


def run_jobs(
    jobs: Sequence[ProgramJob],
    settings: Settings,
    n_jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[ProgramOutcome]:
    """Process every job; outcomes in job order."""
    if not jobs:
        return []
    if scheduler:
        return _run_dask(jobs, settings, scheduler, progress)
    n_jobs = default_jobs() if n_jobs is None else n_jobs
    with _progress(len(jobs), progress) as bar:
        if n_jobs <= 1 or len(jobs) == 1:
            return list(_tick(map(lambda job: process_program(job, settings), jobs), bar))
        with ProcessPoolExecutor(max_workers=min(n_jobs, len(jobs)), initializer=warm_up_worker) as pool:
            chunk = max(1, len(jobs) // (8 * n_jobs))
            results = pool.map(process_program, jobs, [settings] * len(jobs), chunksize=chunk)
            return list(_tick(results, bar))


def _tick(results: Iterator[ProgramOutcome], bar) -> Iterator[ProgramOutcome]:
    for outcome in results:
        bar.update(1)
        yield outcome


def _run_dask(jobs, settings, address: str, progress: bool) -> list[ProgramOutcome]:
    """One Dask task per program file; results gathered here, files written by the caller."""
    try:
        from distributed import Client
    except ImportError:
        raise KrlError("--scheduler needs Dask: pip install 'krlopt[dask]'") from None
    try:
        client = Client(address, timeout="10s")
    except OSError as exc:
        raise KrlError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        futures = client.map(process_program, list(jobs), settings=settings, pure=False)
        outcomes: list[ProgramOutcome | None] = [None] * len(futures)
        index = {f.key: i for i, f in enumerate(futures)}
        from distributed import as_completed

        with _progress(len(futures), progress) as bar:
            for future in as_completed(futures):
                outcomes[index[future.key]] = future.result()
                bar.update(1)
        return outcomes  # type: ignore[return-value]
    finally:
        client.close()

