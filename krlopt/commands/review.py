"""`krlopt review ORIGDIR OUTDIR -o review.html`: one self-contained page to check before commissioning."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import where
from ..pipeline import Settings
from ._common import dynamics_options, given_on_command_line, motion_options, variant_choice, variant_options


@click.command("review")
@click.argument("orig", type=click.Path(path_type=Path))
@click.argument("out", type=click.Path(path_type=Path))
@click.option("-o", "--output", "page", type=click.Path(path_type=Path, dir_okay=False), required=True,
              help="The HTML page to write (replaced atomically).")
@dynamics_options()
@motion_options
@variant_options
@click.option("--tradeoff", "tradeoff_text", default="0,0.05,0.1,0.2", show_default=True, metavar="S,S,...",
              help="Time budgets [s beyond the original] of each move's time-energy curve ('' for none).")
@click.option("--cell", "cell_path", type=click.Path(path_type=Path, dir_okay=False), default=None,
              metavar="CELL.toml",
              help="The robot cell: obstacles, workspaces, clearance_mm (docs/cell.md).")
@click.option("--jobs", "n_jobs", type=click.IntRange(min=1), default=None,
              help="Worker processes for the moves [default: all cores].")
@click.option("--progress/--no-progress", default=True, help="Progress bar on stderr (on a terminal).")
@click.option("--hints", "hints_path", type=click.Path(exists=True, dir_okay=False), default=None,
              help="Project file with facts the code cannot show, as given to optimize [default: "
                   "krlopt.toml of ORIGDIR, else of OUTDIR].")
def command(orig: Path, out: Path, page: Path, robot, inertia, model, energy_model, motion, time_tolerance,
            slack_s, robust, variant_names, no_compensation, no_friction, tradeoff_text, cell_path, n_jobs,
            progress, hints_path) -> None:
    """Write a review page of the via points krlopt put into OUT (compared with ORIG).

    Per move: the numbers (energy before/after, saving, speed margins, peak torques, TCP
    deviation), plots (axis angles, speeds against their limits, power), the TCP path before
    and after in top, front, side and 3D views (with --cell: the obstacles and the clearance)
    and the diff of its files; then changes without a recognised via point and failures. The
    page has no remote assets (inline CSS and SVG), so it opens on an offline PC. ORIG and OUT
    may be controller archives (.zip, .wvs), read as the folders they hold. Exit 2 when there
    is nothing to review or a folder does not exist.
    """
    from .. import __version__
    from ..backup.archive import is_archive
    from ..emit.write import write_atomic
    from ..report.review import render_review, review_potential, totals

    for root, name in ((orig, "ORIGDIR"), (out, "OUTDIR")):
        if not root.is_dir() and not is_archive(root):
            raise click.UsageError(f"{name} {root}: no such folder or archive")
        if page.resolve().is_relative_to(root.resolve()):
            raise click.UsageError(f"-o {page} is inside {name} {root}: write the page outside both "
                                   "folders (it would change the programs under review)")
    from ..optimize.tradeoff import parse_slacks

    try:
        slacks = parse_slacks(tradeoff_text) if tradeoff_text.strip() else []
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--tradeoff") from None
    settings = Settings(robot=robot, inertia=inertia, model=model, energy_model=energy_model,
                        compensation=not no_compensation, friction=not no_friction,
                        cell=None if cell_path is None else str(cell_path), motion=motion,
                        time_tolerance=time_tolerance, slack_s=slack_s, hints=hints_path,
                        given=given_on_command_line(slack="slack_s"),
                        **variant_choice(robot, robust, variant_names))
    from ..execute import default_jobs

    data = _collect(orig, out, settings, slacks, default_jobs() if n_jobs is None else n_jobs, progress)
    if not data.moves and not data.diffs and not data.failed:
        raise click.UsageError(f"nothing to review: {out} has no changes against {orig}")
    data.meta["version"] = __version__
    html = render_review(data.moves, data.diffs, data.meta, other_moves=data.other_moves, failed=data.failed,
                         potential=review_potential(orig, settings, len(data.moves)))
    write_atomic(page, html.encode("utf-8"))
    t = totals(data.moves)
    click.echo(str(page))
    click.echo(f"{t['moves']} via point(s) in {len(data.diffs)} changed file(s): {t['before_j']:.1f} J -> "
               f"{t['after_j']:.1f} J, saving {t['saving_j']:.1f} J "
               f"({t['saving_pct']:.1f} % of these moves' energy); "
               f"{len(data.failed)} failed", err=True)
    for error in data.failed:
        click.echo(f"Error: {where(error)}: {error.get('message')}", err=True)
    if data.failed:
        raise click.exceptions.Exit(1)


def _collect(orig: Path, out: Path, settings, slacks, n_jobs: int = 1, progress: bool = False):
    """:func:`collect_review` on two folders or archives (read as the folders they hold); the
    page names the archives, never the temporary folders they were unpacked into."""
    from contextlib import ExitStack

    from ..backup.archive import opened_tree
    from ..report.review import collect_review

    with ExitStack() as stack:
        orig_dir, out_dir = (stack.enter_context(opened_tree(p)) for p in (orig, out))
        data = collect_review(orig_dir, out_dir, settings, tradeoff=slacks, n_jobs=n_jobs, progress=progress)
    named = {str(orig_dir): str(orig), str(out_dir): str(out)}
    for key, value in data.meta.items():
        if isinstance(value, str):
            for tmp, shown in named.items():
                value = value.replace(tmp, shown)
            data.meta[key] = value
    return data
