"""The README stays a user's page: short, with the sections the issues require, and every
section that moved out of it findable in docs/."""

from __future__ import annotations

import re

from tools.doc_runs import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")
HEADINGS = [h.strip() for h in re.findall(r"^## (.+)$", README, re.M)]


def test_readme_is_at_most_300_lines():
    assert len(README.splitlines()) <= 300


def test_readme_has_the_sections_users_need_in_order():
    wanted = ["Set-up: two commands", "What a run looks like",
              "Commissioning: record, calibrate, optimise, check, revert", "Flagging moves",
              "The project file", "Where a move starts", "Commands and flags",
              "What krlopt does not know (yet)", "Documentation"]
    assert [h for h in HEADINGS if h in wanted] == wanted


def test_the_two_set_up_commands_are_the_ones_ci_runs():
    blocks = re.findall(r"```sh\n(.+?)\n```", README, re.S)
    assert blocks[0] == ("python3 -m venv .venv && . .venv/bin/activate && python -m pip install . && "
                         "krlopt optimize samples/kleben_seitenwand -o out --report out/report.csv")
    assert blocks[1] == ('python3 -m venv .venv && . .venv/bin/activate && python -m pip install ".[test]" '
                         "&& python -m pytest")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert 'python -m pip install ".[test]"' in ci and "\npython -m pytest\n" in ci


def test_commissioning_lists_the_commands_in_order():
    heading = "## Commissioning: record, calibrate, optimise, check, revert"
    section = README.split(heading)[1].split("\n## ")[0]
    order = ("measure", "calibrate", "optimize", "review", "check", "revert")
    positions = [section.index(f"`krlopt {c}") for c in order]
    assert positions == sorted(positions)


def test_every_docs_page_says_first_what_it_is_for():
    for page in sorted((ROOT / "docs").glob("*.md")):
        body = page.read_text(encoding="utf-8").split("\n\n", 2)
        assert body[0].startswith("# ") and body[1].startswith("What this page is for:"), page.name
