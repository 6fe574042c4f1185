"""`krlopt optimize PATH... -o OUTDIR`: add optimised via points to a whole tree of programs."""

from __future__ import annotations

from pathlib import Path

import click

from ..batch import run_batch
from ..pipeline import SAVING_THRESHOLD_J, SAVING_THRESHOLD_SHARE, Settings
from ..report.moves import batch_document, moves_table, summary_line
from ..robot.description import load_robot
from ._common import (
    dynamics_options,
    finite,
    given_on_command_line,
    json_dumps,
    motion_options,
    variant_choice,
    variant_options,
)


@click.command("optimize")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", "outdir", type=click.Path(path_type=Path),
              help="Output folder: the input tree mirrored, with via points inserted. "
                   "Required unless --dry-run.")
@click.option("--all-ptp", is_flag=True, help="Every PTP move with a known start, not only flagged ones "
                                              "(potential analysis).")
@dynamics_options("Energy model the optimiser minimises.")
@motion_options
@click.option("--config", "config_path", type=click.Path(path_type=Path), default=None,
              help="$config.dat with TOOL_DATA/BASE_DATA/LOAD_DATA [default: found in the backup tree].")
@click.option("--max-deviation", type=click.FloatRange(min=0, max=1e4, min_open=True), default=None,
              metavar="MM", callback=finite,
              help="Reject via points whose TCP path deviates more than MM from the original path.")
@click.option("--adjust", type=click.Choice(["thesis"]), default=None,
              help="Set axes 4-6 of each optimum to its mean with the midpoint (the thesis' eq. 5.13), "
                   "for reproducing the thesis only.")
@click.option("--soft-limit-margin", "soft_limit_margin", type=click.FloatRange(min=0, max=45), default=0.0,
              show_default=True, metavar="DEG", callback=finite,
              help="Keep via points and their motion this far inside the software limits a backup's "
                   "machine data give ($SOFTN_END/$SOFTP_END).")
@click.option("--min-saving", "min_saving_j", type=click.FloatRange(min=0, max=1e6),
              default=SAVING_THRESHOLD_J, show_default=True, metavar="J", callback=finite,
              help="Write a via point only when it saves at least J, and at least "
                   f"{100 * SAVING_THRESHOLD_SHARE:g} % of the move (a smaller saving is a figure of the "
                   "model); a saving that is a model artefact at the grid is never written.")
@variant_options
@click.option("--update", is_flag=True, help="Re-optimise via points krlopt wrote before, in place.")
@click.option("--jobs", "n_jobs", type=click.IntRange(min=1), default=None,
              help="Worker processes [default: all cores].")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on a Dask distributed cluster (e.g. tcp://host:8786).")
@click.option("--cell", "cell_path", type=click.Path(path_type=Path, dir_okay=False), default=None,
              metavar="CELL.toml",
              help="The robot cell: obstacles, workspaces, clearance_mm (docs/cell.md).")
@click.option("--report", "report_path", type=click.Path(path_type=Path), default=None,
              help="Write the per-move potential CSV here.")
@click.option("--hints", "hints_path", type=click.Path(exists=True, dir_okay=False), default=None,
              help="Project file with facts the code cannot show [default: krlopt.toml at the input root].")
@click.option("--dry-run", is_flag=True, help="Compute and report, write no programs.")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True)
@click.option("--progress/--no-progress", default=True, help="Progress bar on stderr for long batches.")
def command(paths, outdir, all_ptp, robot, inertia, model, energy_model, motion, time_tolerance, slack_s,
            config_path, no_compensation, no_friction, max_deviation, adjust, soft_limit_margin, min_saving_j,
            robust, variant_names, update,
            n_jobs, scheduler, cell_path, report_path, hints_path, dry_run, fmt, progress) -> None:
    """Insert an optimised via point before every flagged PTP move (or every PTP with --all-ptp).

    PATH may be program files or whole controller backup trees. The output folder mirrors the
    input (one input folder: its contents; several: one subfolder each); every file without a
    change is copied byte for byte, the inputs are never written. Exit 0 when everything was
    done, 1 when some files or moves failed (they are listed), 2 when nothing could be done.
    """
    if outdir is None and not dry_run:
        raise click.UsageError("give -o OUTDIR (or --dry-run to only compute and report)")
    if model == "thesis2023" and not dry_run:
        raise click.UsageError("--model thesis2023 reproduces the thesis' flawed model (gravity acts "
                               "upward): use it with --dry-run only, never to write programs")
    if adjust is not None and motion != "polynomial" and model != "thesis2023":
        raise click.UsageError("--adjust thesis reproduces the thesis' polynomial: add --motion polynomial")
    load_robot(robot)  # a bad --robot is a usage error before any file is read
    chosen = variant_choice(robot, robust, variant_names)
    if cell_path is not None:
        from ..cell import load_cell

        load_cell(cell_path)  # a bad cell file is an error (file:line:column) before any program is read
    settings = Settings(robot=robot, inertia=inertia, model=model, energy_model=energy_model,
                        all_ptp=all_ptp, dry_run=dry_run, update=update,
                        compensation=not no_compensation, friction=not no_friction,
                        max_deviation_mm=max_deviation,
                        adjust=adjust, cell=None if cell_path is None else str(cell_path),
                        soft_limit_margin_deg=soft_limit_margin, motion=motion,
                        time_tolerance=time_tolerance, slack_s=slack_s, min_saving_j=min_saving_j,
                        hints=hints_path,
                        given=given_on_command_line(slack="slack_s", max_deviation="max_deviation"), **chosen)
    batch = run_batch(list(paths), outdir, settings, config=config_path, n_jobs=n_jobs,
                      scheduler=scheduler, report_path=report_path, progress=progress)
    if fmt == "json":
        doc = batch_document(batch.moves, batch.files, batch.summary)
        doc["warnings"] = list(batch.warnings)
        click.echo(json_dumps(doc))
    else:
        if batch.moves:
            click.echo(moves_table(batch.moves))
        click.echo(summary_line(batch.summary, dry_run))
    for error in batch.errors:
        click.echo(f"Error: {error}", err=True)
    for warning in batch.warnings:
        click.echo(f"Warning: {warning}", err=True)
    if batch.exit_code:
        raise click.exceptions.Exit(batch.exit_code)
