"""`krlopt simulate` (placeholder until its issue lands)."""

import click


@click.command("simulate")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt simulate is not implemented yet")
