"""docs/cli.md is what the click commands print, and every --help points at its docs page."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from krlopt.cli import DOCS_PAGES, cli, docs_page
from tools.doc_runs import PAGES_FROM_OTHER_BRANCHES
from tools.make_cli_docs import PAGE, ROOT, render


def test_cli_page_is_a_fresh_generation():
    assert PAGE.read_text(encoding="utf-8") == render(), (
        "docs/cli.md differs from the click commands: run `python tools/make_cli_docs.py`")


def test_the_page_lists_every_command_and_option():
    text = PAGE.read_text(encoding="utf-8")
    for name, command in cli.commands.items():
        assert f"## krlopt {name}\n" in text
        for param in command.params:
            for opt in getattr(param, "opts", []):
                if opt.startswith("-"):
                    assert opt in text, f"{name}: {opt} missing from docs/cli.md"


@pytest.mark.parametrize("name", sorted(cli.commands))
def test_help_ends_with_its_docs_page(name):
    result = CliRunner().invoke(cli, [name, "--help"], prog_name="krlopt")
    assert result.exit_code == 0
    page = docs_page(name)
    assert result.output.rstrip().endswith(f"Docs: {page}")
    assert (ROOT / page).is_file() or Path(page).name in PAGES_FROM_OTHER_BRANCHES, (
        f"{name} points at a missing {page}")


def test_group_help_points_at_the_readme_and_the_reference():
    result = CliRunner().invoke(cli, ["--help"], prog_name="krlopt")
    assert "Docs: README.md" in result.output and "docs/cli.md" in result.output


def test_the_mapping_names_pages_in_docs():
    assert all(p.startswith("docs/") and p.endswith(".md") for p in DOCS_PAGES.values())
