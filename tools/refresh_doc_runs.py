"""Re-run the `$ krlopt ...` commands README.md and docs/ quote and rewrite their output blocks.

    python tools/refresh_doc_runs.py            # rewrite every page whose runs print otherwise
    python tools/refresh_doc_runs.py --check    # only list the runs that differ (exit 1)
    python tools/refresh_doc_runs.py docs/energy.md   # one page

A block that shows only a run's first lines and then ``...`` gets the new first lines (one
showing ``...`` and the last lines, the new last lines); one elided in the middle is listed
for a hand edit (where to cut is the author's choice). Blocks marked
``<!-- not checked -->`` and blocks needing an absent ../shared are left alone.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tools.doc_runs import SHARED, Session, compare, pages, runs_of  # noqa: E402


def refresh(page: Path, session: Session, check: bool) -> list[str]:
    """Rewrite ``page``'s output blocks that differ (unless ``check``); what differed."""
    lines = page.read_text(encoding="utf-8").split("\n")
    changed, notes = False, []
    for run in reversed(runs_of(page)):  # from the bottom, so earlier line numbers stay valid
        if run.skip or (run.needs_shared and not SHARED.is_dir()):
            continue
        stdout = session.stdout(run)
        if compare(run.expected, stdout) is None:
            continue
        notes.append(f"{run.name}: {run.command}")
        if check:
            continue
        start, end = run.out_lines
        new = stdout.rstrip("\n").split("\n")
        elided = [i for i, x in enumerate(run.expected) if x.strip() == "..."]
        if elided == [len(run.expected) - 1]:  # a head and `...`: the head is the first lines
            new = new[:len(run.expected) - 1] + [run.expected[-1]]
        elif elided == [0]:  # `...` and a tail: the tail is the last lines
            new = [run.expected[0]] + new[len(new) - (len(run.expected) - 1):]
        elif elided:
            notes[-1] += "  (elided in the middle: edit by hand)"
            continue
        lines[start:end] = new
        changed = True
    if changed:
        from krlopt.emit.write import write_atomic

        write_atomic(page, "\n".join(lines).encode("utf-8"))
    return notes[::-1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", type=Path,
                        help="pages to refresh (default: README.md, docs/*.md)")
    parser.add_argument("--check", action="store_true", help="list the runs that differ, change nothing")
    args = parser.parse_args(argv)
    chosen = [p.resolve() for p in args.pages] or pages()
    with tempfile.TemporaryDirectory() as scratch:
        session = Session(Path(scratch))
        notes = [n for page in chosen for n in refresh(page, session, args.check)]
    for note in notes:
        print(note)
    if not notes:
        print(f"every quoted run in {len(chosen)} page(s) prints what its page shows")
    if notes and not args.check:
        print("figures quoted in the prose around the blocks are not rewritten: look at them too")
    return 1 if notes and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
