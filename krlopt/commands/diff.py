"""`krlopt diff ORIGDIR OUTDIR`: unified diff of every file krlopt changed."""

from __future__ import annotations

from pathlib import Path

import click

from ..report.diff import tree_diff


@click.command("diff")
@click.argument("orig", type=click.Path(exists=True, path_type=Path))
@click.argument("out", type=click.Path(exists=True, path_type=Path))
@click.option("-U", "--context", type=click.IntRange(min=0), default=3, show_default=True,
              help="Lines of context.")
@click.option("--stat", is_flag=True, help="Only a summary line per changed file.")
def command(orig: Path, out: Path, context: int, stat: bool) -> None:
    """Unified diff of every changed file between ORIG and OUT (exit 0 also when they differ).

    ORIG and OUT are folders, files or controller archives (.zip, .wvs: their entries).

    Lines are compared without their line ends, so a CRLF program diffs as cleanly as an LF
    one; a file krlopt changed only by added lines shows only '+' lines.
    """
    from contextlib import ExitStack

    from ..backup.archive import opened_tree

    with ExitStack() as stack:  # an archive (.zip, .wvs) is read as the folder it holds
        a, b = (stack.enter_context(opened_tree(p)) for p in (orig, out))
        diffs = tree_diff(a, b, context)
    for d in diffs:
        if stat:
            click.echo(f"{d.status:8} {d.path}  +{d.added_lines} -{d.removed_lines}")
        elif d.binary:
            click.echo(f"Binary files a/{d.path} and b/{d.path} differ")
        else:
            click.echo(d.diff, nl=False)
    click.echo(f"{len(diffs)} file(s) differ", err=True)
