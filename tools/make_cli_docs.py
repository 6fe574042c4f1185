"""Write docs/cli.md from krlopt's click commands: each command's --help, as a user sees it.

    python tools/make_cli_docs.py           # rewrite docs/cli.md
    python tools/make_cli_docs.py --check   # exit 1 when docs/cli.md differs from a fresh one

The page is generated, never edited: tests/test_cli_docs.py fails when the committed file
differs from a fresh generation, so a new command or option shows here after one run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "cli.md"
WIDTH = 100  # fixed, so the page does not depend on the terminal it was made in

HEADER = """\
# Command reference

What this page is for: every krlopt command with every option, exactly as `--help` prints
it. It is generated from the click commands by `python tools/make_cli_docs.py` (do not edit
it by hand; `tests/test_cli_docs.py` fails when it differs from a fresh generation). The
contract these commands keep for scripts (JSON fields, exit codes) is in the project's CLI
contract; the workflow that strings them together is in the [README](../README.md).
"""


def _help(path: list[str]) -> str:
    """What ``krlopt PATH... --help`` prints, at the fixed width."""
    from click.testing import CliRunner

    from krlopt.cli import cli

    result = CliRunner().invoke(cli, [*path, "--help"], prog_name="krlopt", terminal_width=WIDTH,
                                max_content_width=WIDTH)
    if result.exit_code != 0:
        raise RuntimeError(f"krlopt {' '.join(path)} --help failed: {result.output}")
    return result.output.rstrip()


def render() -> str:
    """The whole page for the current ``krlopt.cli.cli`` group."""
    from krlopt.cli import cli

    names = sorted(cli.commands)
    out = [HEADER, "Commands: " + ", ".join(f"[`{n}`](#krlopt-{n})" for n in names) + ".", "",
           "## krlopt", "", "```text", _help([]), "```", ""]
    for name in names:
        out += [f"## krlopt {name}", "", "```text", _help([name]), "```", ""]
    return "\n".join(out).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report whether the page is current")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        current = PAGE.read_text(encoding="utf-8") if PAGE.exists() else ""
        if current != text:
            print(f"{PAGE.relative_to(ROOT)} is out of date: run python tools/make_cli_docs.py",
                  file=sys.stderr)
            return 1
        return 0
    PAGE.parent.mkdir(exist_ok=True)
    from krlopt.emit.write import write_atomic

    write_atomic(PAGE, text.encode("utf-8"))
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
