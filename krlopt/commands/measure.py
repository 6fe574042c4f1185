"""`krlopt measure` (placeholder until its issue lands)."""

import click


@click.command("measure")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt measure is not implemented yet")
