"""The `$ krlopt ...` runs that README.md and docs/*.md quote, found, run and compared.

A run is a fenced block whose lines start with ``$ krlopt``: the lines after each command, up
to the next ``$`` line or the end of the block, are what it prints on stdout. A line ``...``
stands for any number of lines. ``<!-- not checked: REASON -->`` on the line before the fence
exempts the block. Commands run in one scratch folder per session holding a copy of
``samples/`` (and ``../shared`` linked beside it when it exists), each page's commands in page
order, the same command once. Used by ``tests/test_doc_runs.py`` and
``tools/refresh_doc_runs.py``.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("KRLOPT_SHARED", ROOT.parent / "shared"))
REL_TOL = 0.002  # numbers agree within 0.2 %, decimals also within one unit of their last digit
TIMEOUT_S = 600
# Pages the other branches of this wave write; a link to one may stand before that branch is
# merged. Drop a name once the page is in docs/.
PAGES_FROM_OTHER_BRANCHES = {"robust.md", "motion-variants.md", "commissioning.md", "calibration.md",
                             "project-file.md", "review.md"}
_SKIP = re.compile(r"<!--\s*not checked:\s*(.+?)\s*-->")
_NUMBER = re.compile(r"[-+]?\d[\d,]*(?:\.\d+)?(?:[eE][-+]?\d+)?")


@dataclass(frozen=True)
class Run:
    """One quoted command and the output the page shows for it."""

    page: Path
    line: int  # 1-based line of the ``$`` line
    command: str  # without the ``$ ``
    expected: tuple[str, ...]
    out_lines: tuple[int, int]  # 0-based [start, end) of the output lines in the page
    skip: str | None  # why the block is not checked, or None

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    @property
    def needs_shared(self) -> bool:
        return "../shared" in self.command or "KRLOPT_SHARED" in self.command


def pages() -> list[Path]:
    """README.md and every docs page (docs/cli.md is generated and quotes no runs)."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def runs_of(page: Path) -> list[Run]:
    """The runs quoted on one page, in page order."""
    lines = page.read_text(encoding="utf-8").split("\n")
    found: list[Run] = []
    i = 0
    while i < len(lines):
        if not lines[i].startswith("```"):
            i += 1
            continue
        end = next((j for j in range(i + 1, len(lines)) if lines[j].startswith("```")), len(lines))
        before = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), "")
        mark = _SKIP.search(before)
        starts = [j for j in range(i + 1, end) if lines[j].startswith("$ krlopt ")]
        for k, j in enumerate(starts):
            stop = starts[k + 1] if k + 1 < len(starts) else end
            found.append(Run(page, j + 1, lines[j][2:].strip(), tuple(lines[j + 1:stop]), (j + 1, stop),
                             mark.group(1) if mark else None))
        i = end + 1
    return found


def all_runs() -> list[Run]:
    return [r for page in pages() for r in runs_of(page)]


class Session:
    """One scratch folder, and the stdout of every command run in it (each command once)."""

    def __init__(self, scratch: Path):
        self.work = scratch / "work"
        self.work.mkdir(parents=True, exist_ok=True)
        if not (self.work / "samples").exists():
            shutil.copytree(ROOT / "samples", self.work / "samples")
        if SHARED.is_dir() and not (scratch / "shared").exists():
            (scratch / "shared").symlink_to(SHARED, target_is_directory=True)
        self.outputs: dict[str, str] = {}

    def stdout(self, run: Run) -> str:
        """The stdout of ``run`` after the page's earlier runs (they may make its inputs)."""
        for earlier in runs_of(run.page):
            if earlier.line >= run.line:
                break
            if earlier.skip is None:
                self._run(earlier.command)
        return self._run(run.command)

    def _run(self, command: str) -> str:
        if command not in self.outputs:
            argv = shlex.split(command)
            env = {**os.environ, "PYTHONPATH": os.pathsep.join(
                [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
            done = subprocess.run([sys.executable, "-m", *argv], cwd=self.work, env=env,
                                  capture_output=True, text=True, timeout=TIMEOUT_S)
            if done.returncode not in (0, 1, 3):  # 3: check's 'a via point is over its budget', a result
                raise RuntimeError(f"`{command}` exited {done.returncode}:\n{done.stderr[-2000:]}")
            self.outputs[command] = done.stdout
        return self.outputs[command]


def _split(line: str) -> tuple[list[str], list[str]]:
    """Text between the numbers (runs of spaces as one) and the numbers of one line."""
    line = " ".join(line.split())
    return _NUMBER.split(line), _NUMBER.findall(line)


def _numbers_agree(want: str, got: str) -> bool:
    try:
        w, g = float(want.replace(",", "")), float(got.replace(",", ""))
    except ValueError:
        return want == got
    digits = want.split(".")[1] if "." in want and "e" not in want.lower() else ""
    unit = 10.0 ** -len(digits) if digits else 0.0  # counts and other integers: 0.2 % only
    return abs(w - g) <= max(REL_TOL * abs(w), unit) + 1e-12


def line_differs(want: str, got: str) -> str | None:
    """Why ``got`` is not the line ``want`` (None when they agree)."""
    (wt, wn), (gt, gn) = _split(want), _split(got)
    if wt != gt or len(wn) != len(gn):
        return f"page: {want.strip()!r}\nrun:  {got.strip()!r}"
    bad = [(w, g) for w, g in zip(wn, gn, strict=True) if not _numbers_agree(w, g)]
    if bad:
        return f"page: {want.strip()!r}\nrun:  {got.strip()!r}\nnumbers: " + ", ".join(
            f"{w} -> {g}" for w, g in bad)
    return None


def compare(expected: tuple[str, ...], stdout: str) -> str | None:
    """None when the output matches the page's lines (``...`` = any lines), else the first
    difference."""
    got = stdout.rstrip("\n").split("\n")
    chunks: list[list[str]] = [[]]
    for line in expected:
        if line.strip() == "...":
            chunks.append([])
        else:
            chunks[-1].append(line)
    pos = 0
    for k, chunk in enumerate(chunks):
        if not chunk:
            continue
        last = k == len(chunks) - 1
        anchored = k == 0
        candidates = [pos] if anchored else range(pos, len(got) - len(chunk) + 1)
        if last and not anchored:
            candidates = [len(got) - len(chunk)]
        hit, why = None, None
        for start in candidates:
            if start < pos or start + len(chunk) > len(got):
                continue
            why = next((d for w, g in zip(chunk, got[start:start + len(chunk)], strict=True)
                        if (d := line_differs(w, g))), None)
            if why is None:
                hit = start
                break
        if hit is None:
            if why is None:
                return f"the run printed {len(got)} line(s); the page expects more:\n" + "\n".join(chunk)
            return why
        pos = hit + len(chunk)
    if len(chunks) == 1 and pos != len(got):
        more = "\n".join(got[pos:pos + 3])
        return f"the run printed {len(got) - pos} line(s) more than the page shows:\n{more}"
    return None
