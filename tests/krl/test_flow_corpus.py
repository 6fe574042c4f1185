"""The start analysis on the real corpus (../shared/corpus/krl): figures and hand-checked moves.

Before the flow analysis (straight-line code only, no tree), 24 of the 59 PTP moves whose
target resolved had a known start. The expectations below were checked by reading the files.
"""

import pytest

from krlopt.commands.scan import scan_paths


@pytest.fixture(scope="module")
def corpus_scan(corpus_dir):
    doc = scan_paths([corpus_dir], all_ptp=True)
    return {(p["src"].split("krl/", 1)[1], m["line"]): m for p in doc["programs"] if p["src"]
            for m in p["motions"]}


def _ptp_resolving(rows):
    return [m for m in rows.values() if m["kind"] in ("PTP", "SPTP") and m["end_known"]]


def test_every_unknown_start_says_why_and_no_known_start_has_rivals(corpus_scan):
    for m in corpus_scan.values():
        if m["start_known"]:
            assert m["start_candidates"] == [] and m["start_point"]
        else:
            assert m["reason"]  # the flow's, or why its start point does not resolve (IK, ...)


def test_corpus_figures(corpus_scan):
    """The exact figures: a change in either direction is a change of the analysis to explain
    (59 resolving and 24 known before the flow analysis; 84 with XHOME from $config.dat and
    TOOL_DATA found in flattened backups; 37 known with calls, interrupts and the tree; 70 and
    36 since each repository of the corpus is a backup of its own: 14 ends and one start were
    points or the $config.dat of another repository)."""
    motions = list(corpus_scan.values())
    moves = _ptp_resolving(corpus_scan)
    known = [m for m in moves if m["start_known"]]
    dead = [m for m in moves if "no path from the start" in m["reason"]]
    print(f"\nPTP moves whose target resolves: {len(moves)}, start known: {len(known)}, "
          f"dead code: {len(dead)}")
    assert len(motions) == 262
    assert sum(m["kind"] in ("PTP", "SPTP") for m in motions) == 148
    assert sum(m["start_known"] for m in motions) == 39
    assert (len(moves), len(known), len(dead)) == (70, 36, 0)


@pytest.mark.parametrize("where, start, line", [
    # SPTP XPTL1 inside IF limpieza: the robot is at XHOME from line 42
    (("Aleynikovich__Zinkerreka/KRC__R1__Program__Work__C2_CicloCompleto.src", 51), "XHOME", 42),
    # the second move of a CASE starts where the first of the same CASE ends
    (("khrzysio__KRC4_test/R1__Program__Standard__ChangeStation.src", 126), "aMillVertLeftHSD", 125),
    # after SWITCH: every CASE of ReachMillVert starts at aAboveMillTable (line 251)
    (("khrzysio__KRC4_test/R1__Program__Standard__ChangeStation.src", 258), "aAboveMillTable", 251),
    (("luciagumbau228__TFG/R1__Program__masref_user.src", 35), "XMMD_ORIGIN", 25),
])
def test_hand_checked_known_starts(corpus_scan, where, start, line):
    m = corpus_scan[where]
    assert m["start_known"] and m["start_point"] == start and m["start_line"] == line


def test_start_known_but_not_borrowed_from_another_repository(corpus_scan):
    """PTP XHOME in three nested IFs after PTP XTopoCheckP1 (no motion between): the flow knows
    the start, but the repository has no $config.dat; its TOOL_DATA[1] and XHOME were another
    repository's when the corpus was one tree."""
    m = corpus_scan[("paulovictor237__KUKA-Paletizador/Extras__Addons__CheckCamadaP1.src", 36)]
    assert (m["start_point"], m["start_line"]) == ("XTopoCheckP1", 22)
    assert not m["start_known"] and not m["end_known"]
    assert "TOOL_DATA[1] is not in $config.dat" in m["reason"]
    assert "XHOME is not a declared point" in m["reason"]


@pytest.mark.parametrize("where, why", [
    # teach points kept after GOTO FINAL: the program never runs them
    (("ingeniado__KRC4-Robot-Palletizer/Program__SACO_5__saco_5_m1.src", 303), "no path from the start"),
    # Leave*/Reach* routines of ChangeStation: entered before any motion of the program, and
    # SetVel() calls SetBaseTool(), whose source the corpus does not have
    (("khrzysio__KRC4_test/R1__Program__Standard__ChangeStation.src", 93), "SetBaseTool()"),
    # the first motion of a program: the robot is wherever it was
    (("Aleynikovich__Zinkerreka/KRC__R1__Program__Work__C2_CicloCompleto.src", 42),
     "first motion of routine"),
    # RSI_MOVECORR moves the robot by the sensor's corrections
    (("ros-industrial__kuka_experimental/kuka_rsi_hw_interface__krl__KR_C4__ros_rsi.src", 92),
     "RSI_MOVECORR()"),
])
def test_hand_checked_unknown_starts(corpus_scan, where, why):
    m = corpus_scan[where]
    assert not m["start_known"] and why in m["reason"]


def test_top_five_hints_give_most_moves_a_known_start(corpus_dir, tmp_path):
    """#26 done-when on the corpus' largest backup (khrzysio__KRC4_test, one robot cell): the
    top five hints scan proposes, written unchanged into a file and given with --hints, give a
    known start to >= 80 % of the PTP moves whose end is known (34 of 54 without them)."""
    backup = corpus_dir / "khrzysio__KRC4_test"
    doc = scan_paths([backup], all_ptp=True, blockers=True)
    hints = [b["hint"] for b in doc["blockers"] if b["hint"]][:5]
    assert [b["unlocks_after"] for b in doc["blockers"][:3]] == sorted(
        b["unlocks_after"] for b in doc["blockers"][:3])  # taken together, hints never lose a move
    (tmp_path / "krlopt.toml").write_text("\n".join(hints))
    after = scan_paths([backup], all_ptp=True, hints_path=tmp_path / "krlopt.toml")

    def figures(d):
        moves = [m for p in d["programs"] for m in p["motions"]
                 if m["kind"] in ("PTP", "SPTP") and m["end_known"]]
        return len(moves), sum(m["start_known"] for m in moves)

    assert figures(doc) == (54, 34)
    total, known = figures(after)
    print(f"\nknown starts with the top five hints: {known} of {total}")
    assert total == 54 and known >= 0.8 * total


def _end_known_starts(doc):
    moves = [m for p in doc["programs"] for m in p["motions"]
             if m["kind"] in ("PTP", "SPTP") and m["end_known"]]
    return len(moves), sum(m["start_known"] for m in moves)


@pytest.fixture(scope="module")
def corpus_ranked(corpus_dir):
    return scan_paths([corpus_dir], all_ptp=True, blockers=True)


def test_the_corpus_is_ten_backups_and_none_borrows_from_another(corpus_dir, corpus_scan):
    """Each repository of the corpus is a backup of its own: every move's start and end are what
    the repository alone gives (before: 14 ends and one start came from another repository's
    points or $config.dat)."""
    from krlopt.krl.discover import backups_in

    repos = sorted(p for p in corpus_dir.iterdir() if p.is_dir())
    assert backups_in(corpus_dir) == repos
    for repo in repos:
        alone = scan_paths([repo], all_ptp=True)
        for p in alone["programs"]:
            for m in p["motions"]:
                together = corpus_scan[(p["src"].split("krl/", 1)[1], m["line"])] if p["src"] else None
                if together is not None:
                    assert (together["start_known"], together["end_known"], together["start_point"]) == (
                        m["start_known"], m["end_known"], m["start_point"]), (p["src"], m["line"])


def test_ranking_per_backup_json_shape(corpus_ranked):
    backups = corpus_ranked["backups"]
    assert [b["backup"] for b in backups][:2] == ["Aleynikovich__Zinkerreka", "CentroEPiaggio__kuka-lwr"]
    assert sum(b["moves_found"] for b in backups) == 148
    assert (sum(b["end_known"] for b in backups), sum(b["start_known"] for b in backups)) == (70, 36)
    assert sum(b["resolvable"] for b in backups) == corpus_ranked["resolvable"]
    for b in backups:
        for blocker in b["blockers"]:
            assert blocker["hint"] is None or f'backup = "{b["backup"]}"' in blocker["hint"]


def test_top_five_hints_per_backup_on_the_whole_corpus(corpus_dir, corpus_ranked, tmp_path):
    """#26 done-when on the corpus as one root, the top five hints of each backup written
    unchanged into one file: 36 of 70 end-known moves have a known start before, 60 of 75 (80 %)
    with them (54 of 70 before the flow followed $AXIS_ACT, relative moves and frame
    expressions, and before scan resolved an end without Status and Turn near its start and
    a start without them along the motions before it, as optimize does: 5 SobreMesa moves of
    luciagumbau228__TFG end known now). Of the 15 left, 8 ChangeStation moves come from one of
    several points after a SWITCH of stations (no one start), the others follow a call without
    source beyond the top five, a target computed at run time, an RSI run, or start at a point
    out of the robot's reach."""
    hints = [h for b in corpus_ranked["backups"] for h in [x["hint"] for x in b["blockers"] if x["hint"]][:5]]
    (tmp_path / "krlopt.toml").write_text("\n".join(hints))
    after = scan_paths([corpus_dir], all_ptp=True, hints_path=tmp_path / "krlopt.toml")
    assert _end_known_starts(corpus_ranked) == (70, 36)
    total, known = _end_known_starts(after)
    print(f"\nknown starts with the top five hints per backup: {known} of {total}")
    assert (total, known) == (75, 60) and known >= 0.8 * total
