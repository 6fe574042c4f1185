"""Every relative link in README.md and docs/ points at a file that exists, and at a heading
of it when it names one (GitHub's anchors)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tools.doc_runs import PAGES_FROM_OTHER_BRANCHES, ROOT, pages

_LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    return {anchor(m.group(1)) for m in re.finditer(r"^#+\s*(.+)$", text, re.M)}


def links():
    for page in pages():
        text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
        for target in _LINK.findall(text):
            if not re.match(r"[a-z]+:", target):
                yield page, target


LINKS = list(links())


def test_anchor_rule():
    assert anchor("What krlopt does not know (yet), in full") == "what-krlopt-does-not-know-yet-in-full"
    assert anchor("Commissioning: record, calibrate, optimise, check, revert") == \
        "commissioning-record-calibrate-optimise-check-revert"


@pytest.mark.parametrize(("page", "target"), LINKS, ids=[f"{p.name}->{t}" for p, t in LINKS])
def test_link_resolves(page: Path, target: str):
    path, _, fragment = target.partition("#")
    file = (page.parent / path).resolve() if path else page
    if not file.exists():
        assert file.name in PAGES_FROM_OTHER_BRANCHES and file.parent == ROOT / "docs", (
            f"{page.relative_to(ROOT)}: {target} does not exist")
        return
    if fragment and file.suffix == ".md":
        assert fragment in anchors(file), f"{page.relative_to(ROOT)}: no heading #{fragment} in {file.name}"
