"""`krlopt diff` (placeholder until its issue lands)."""

import click


@click.command("diff")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt diff is not implemented yet")
