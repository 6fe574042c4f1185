"""The review's controller variants: its per-variant figures equal optimize's ``variant_results`` for
the same move, the worst variant is the one the via costs most time, the page shows the table,
the range and the worst variant's speeds, and ``--nominal`` shows none of it."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.pipeline import Settings
from krlopt.report.review import VariantRun, collect_review, totals, worst_variant

from ..conftest import SAMPLES
from .test_review import check

SAMPLE = SAMPLES / "kleben_seitenwand"


@pytest.fixture(scope="module")
def optimised(tmp_path_factory):
    """The thesis sample optimised robustly (the default): its output tree and optimize's move."""
    out = tmp_path_factory.mktemp("variants") / "out"
    r = CliRunner().invoke(cli, ["optimize", str(SAMPLE), "-o", str(out), "--format", "json",
                                 "--no-progress", "--jobs", "1"])
    assert r.exit_code == 0, r.output
    (move,) = [m for m in json.loads(r.stdout)["moves"] if m["status"] == "optimized"]
    assert len(move["variant_results"]) >= 2, "the sample robot has controller variants"
    return out, move


@pytest.fixture(scope="module")
def reviewed(optimised):
    out, _ = optimised
    data = collect_review(SAMPLE, out, Settings(), tradeoff=())
    (move,) = data.moves
    return data, move


def test_variant_figures_equal_optimizes_variant_results(optimised, reviewed):
    _, opt = optimised
    _, move = reviewed
    assert [v.name for v in move.variants] == [v["name"] for v in opt["variant_results"]]
    for mine, theirs in zip(move.variants, opt["variant_results"], strict=True):
        assert mine.energy_before_j == pytest.approx(theirs["energy_initial_j"], abs=0.1), mine.name
        assert mine.energy_after_j == pytest.approx(theirs["energy_optimized_j"], abs=0.1), mine.name
        assert mine.duration_before_s == pytest.approx(theirs["duration_before_s"], abs=1e-3), mine.name
        assert mine.duration_after_s == pytest.approx(theirs["duration_after_s"], abs=1e-3), mine.name
    low, high = move.saving_pct_range
    assert [low, high] == pytest.approx(opt["saving_pct_range"], abs=0.01)
    assert move.worst_time_change_s == pytest.approx(opt["time_change_s"], abs=1e-3)


def test_worst_variant_takes_the_most_time(optimised, reviewed):
    _, opt = optimised
    _, move = reviewed
    changes = {v["name"]: v["duration_after_s"] - v["duration_before_s"] for v in opt["variant_results"]}
    slowest = max(changes, key=changes.get)
    assert sorted(changes.values())[-1] - sorted(changes.values())[-2] > 1e-3, "no tie on the sample"
    assert move.worst_variant == slowest
    assert slowest != "default"
    assert move.worst_curves is not None
    # the curves are the worst variant's own: it ends when that variant's program with the via ends
    worst = next(v for v in move.variants if v.name == slowest)
    assert move.worst_curves.times_after[-1] == pytest.approx(worst.duration_after_s, abs=0.005)


def test_a_tie_in_time_goes_to_the_smaller_saving():
    runs = [VariantRun("default", 1.5, 1.52, 100.0, 90.0),
            VariantRun("a", 1.6, 1.63, 100.0, 80.0),
            VariantRun("b", 1.4, 1.43, 100.0, 95.0),  # the same +0.03 s as a, saves 5 % instead of 20 %
            VariantRun("c", 1.5, 1.51, 100.0, 99.0)]
    assert worst_variant(runs).name == "b"
    assert worst_variant([]) is None


def test_total_range_sums_each_variant_over_the_moves(reviewed):
    _, move = reviewed
    t = totals([move, move])
    assert t["saving_pct_range"] == pytest.approx(move.saving_pct_range)  # two equal moves: the same shares


def test_page_shows_the_variants_the_worst_and_the_range(optimised, tmp_path):
    out, opt = optimised
    page = tmp_path / "review.html"
    r = CliRunner().invoke(cli, ["review", str(SAMPLE), str(out), "-o", str(page), "--tradeoff", "",
                                 "--jobs", "1"])
    assert r.exit_code == 0, r.output
    html = page.read_text(encoding="utf-8")
    assert check(html).errors == []
    summary = html[html.index('id="moves"'):html.index("</table>", html.index('id="moves"'))]
    low, high = opt["saving_pct_range"]
    assert f"{opt['saving_pct']:.1f} ({low:.1f}–{high:.1f})" in summary
    section = html[html.index('class="variants"'):]
    table = section[:section.index("</table>")]
    changes = {v["name"]: v["duration_after_s"] - v["duration_before_s"] for v in opt["variant_results"]}
    slowest = max(changes, key=changes.get)
    assert table.count('class="worst"') == 1
    worst_row = table[table.index('class="worst"'):]
    assert worst_row[:worst_row.index("</tr>")].count(slowest) == 1
    for v in opt["variant_results"]:
        assert f"<th>{v['name']}" in table
        assert f"{v['energy_optimized_j']:.1f}" in table
    assert f"the worst variant, {slowest} (right)" in section


def test_nominal_review_has_no_variant_section(optimised, tmp_path):
    out, _ = optimised
    page = tmp_path / "review.html"
    r = CliRunner().invoke(cli, ["review", str(SAMPLE), str(out), "-o", str(page), "--tradeoff", "",
                                 "--jobs", "1", "--nominal"])
    assert r.exit_code == 0, r.output
    html = page.read_text(encoding="utf-8")
    assert "Controller variants</h3>" not in html and 'class="variants"' not in html
    assert "the worst variant" not in html
    assert "nominal only (--nominal)" in html
    data = collect_review(SAMPLE, out, Settings(nominal=True), tradeoff=())
    assert all(not m.variants and m.saving_pct_range is None for m in data.moves)


def test_page_when_the_nominal_model_is_the_worst():
    """Hand-made records: the nominal one takes the most time, so there is no second chart; the
    range and the marked row follow the records."""
    from krlopt.report.review import render_review

    from .test_review import hand_move

    runs = [VariantRun("default", 1.2, 1.25, 1234.5, 1000.25),
            VariantRun("wrist_capped", 1.3, 1.31, 1300.0, 1200.0)]
    move = hand_move(variants=runs, worst_variant=worst_variant(runs).name)
    html = render_review([move], [], {})
    assert check(html).errors == []
    assert move.worst_variant == "default"
    assert "The nominal model is the worst variant" in html
    assert "the worst variant," not in html
    low, high = 100 * 100 / 1300, 100 * 234.25 / 1234.5  # 7.7 and 19.0 %
    assert f"19.0 ({low:.1f}–{high:.1f})" in html
    row = html[html.index('<tr class="worst">'):]
    assert row[:row.index("</tr>")].startswith('<tr class="worst"><th>default (nominal)')
