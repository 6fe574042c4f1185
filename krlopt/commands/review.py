"""`krlopt review ORIGDIR OUTDIR -o review.html`: one self-contained page to check before commissioning."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import where
from ..pipeline import Settings
from ._common import dynamics_options, given_on_command_line, motion_options


@click.command("review")
@click.argument("orig", type=click.Path(path_type=Path))
@click.argument("out", type=click.Path(path_type=Path))
@click.option("-o", "--output", "page", type=click.Path(path_type=Path, dir_okay=False), required=True,
              help="The HTML page to write (replaced atomically).")
@dynamics_options()
@motion_options
@click.option("--tradeoff", "tradeoff_text", default="0,0.05,0.1,0.2", show_default=True, metavar="S,S,...",
              help="Time budgets [s beyond the original] of each move's time-energy curve ('' for none).")
@click.option("--cell", "cell_path", type=click.Path(path_type=Path, dir_okay=False), default=None,
              metavar="CELL.toml",
              help="The robot cell: obstacles, workspaces, clearance_mm (docs/cell.md).")
@click.option("--hints", "hints_path", type=click.Path(exists=True, dir_okay=False), default=None,
              help="Project file with facts the code cannot show, as given to optimize [default: "
                   "krlopt.toml of ORIGDIR, else of OUTDIR].")
def command(orig: Path, out: Path, page: Path, robot, inertia, model, energy_model, motion, time_tolerance,
            slack_s, no_compensation, no_friction, tradeoff_text, cell_path, hints_path) -> None:
    """Write a review page of the via points krlopt put into OUT (compared with ORIG).

    Per move: the numbers (energy before/after, saving, speed margins, peak torques, TCP
    deviation), plots (axis angles, speeds against their limits, power), the TCP path before
    and after in top, front, side and 3D views (with --cell: the obstacles and the clearance)
    and the diff of its files; then changes without a recognised via point and failures. The
    page has no remote assets (inline CSS and SVG), so it opens on an offline PC. Exit 2 when there is nothing
    to review or a folder does not exist.
    """
    from .. import __version__
    from ..emit.write import write_atomic
    from ..report.review import collect_review, render_review, review_potential, totals

    for root, name in ((orig, "ORIGDIR"), (out, "OUTDIR")):
        if not root.is_dir():
            raise click.UsageError(f"{name} {root}: no such folder")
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
                        given=given_on_command_line(slack="slack_s"))
    data = collect_review(orig, out, settings, tradeoff=slacks)
    if not data.moves and not data.diffs and not data.failed:
        raise click.UsageError(f"nothing to review: {out} has no changes against {orig}")
    data.meta["version"] = __version__
    html = render_review(data.moves, data.diffs, data.meta, other_moves=data.other_moves, failed=data.failed,
                         potential=review_potential(orig, settings, len(data.moves)))
    write_atomic(page, html.encode("utf-8"))
    t = totals(data.moves)
    click.echo(str(page))
    click.echo(f"{t['moves']} via point(s) in {len(data.diffs)} changed file(s): {t['before_j']:.1f} J -> "
               f"{t['after_j']:.1f} J, saving {t['saving_j']:.1f} J ({t['saving_pct']:.1f} %); "
               f"{len(data.failed)} failed", err=True)
    for error in data.failed:
        click.echo(f"Error: {where(error)}: {error.get('message')}", err=True)
    if data.failed:
        raise click.exceptions.Exit(1)
