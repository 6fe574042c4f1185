"""The runs README.md and docs/ quote (``$ krlopt ...`` blocks) print what the pages say.

Numbers within 0.2 % (decimals also within one unit of their last digit), the text between
them exactly; see ``tools/doc_runs.py``. When a figure changes on purpose:
``python tools/refresh_doc_runs.py``.
"""

from __future__ import annotations

import pytest

from tools.doc_runs import SHARED, Run, Session, all_runs, compare, line_differs, runs_of

RUNS = all_runs()


@pytest.fixture(scope="session")
def session(tmp_path_factory) -> Session:
    return Session(tmp_path_factory.mktemp("doc_runs"))


@pytest.mark.parametrize("run", RUNS, ids=[r.name for r in RUNS])
def test_quoted_run_prints_what_the_page_shows(run: Run, session: Session):
    if run.skip:
        pytest.skip(f"marked not checked: {run.skip}")
    if run.needs_shared and not SHARED.is_dir():
        pytest.skip(f"needs ../shared (not found at {SHARED})")
    why = compare(run.expected, session.stdout(run))
    assert why is None, (f"{run.name}: `{run.command}` no longer prints what the page shows "
                         f"(refresh with `python tools/refresh_doc_runs.py` if the change is meant):\n{why}")


def test_the_readme_quotes_its_first_run():
    commands = [r.command for r in RUNS if r.page.name == "README.md"]
    assert "krlopt optimize samples/kleben_seitenwand -o out --report out/report.csv" in commands


def test_numbers_are_compared_within_their_printed_precision():
    assert line_differs("a  2558.1 J  +0.029", "a 2558.2 J +0.029") is None  # one unit of the last digit
    assert line_differs("a 2558.1 J", "a 2560.0 J") is None  # within 0.2 %
    assert line_differs("a 2558.1 J", "a 2570.0 J") is not None
    assert line_differs("share 17.7 %", "share 17.7 J") is not None  # text exactly
    assert line_differs("4,560 kWh", "4,561 kWh") is None
    assert line_differs("1 move(s)", "1 move(s) more") is not None
    assert line_differs("1 move(s)", "2 move(s)") is not None  # integers: 0.2 %, no digit slack


def test_ellipsis_stands_for_any_lines():
    out = "head\nx 1\ny 2\ntail 3\n"
    assert compare(("head", "...", "tail 3"), out) is None
    assert compare(("head", "..."), out) is None
    assert compare(("head", "tail 3"), out) is not None
    assert compare(("head", "...", "tail 4"), out) is not None
    assert compare(("head", "x 1", "y 2", "tail 3", "more"), out) is not None


def test_blocks_are_parsed_with_their_marks(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("x\n\n```\n$ krlopt a\none\n$ krlopt b\ntwo\n```\n"
                    "<!-- not checked: timing -->\n```\n$ krlopt c\n```\n", encoding="utf-8")
    runs = runs_of(page)
    assert [(r.command, r.expected, r.skip) for r in runs] == [
        ("krlopt a", ("one",), None), ("krlopt b", ("two",), None), ("krlopt c", (), "timing")]
