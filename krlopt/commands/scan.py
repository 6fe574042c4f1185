"""`krlopt scan` (placeholder until its issue lands)."""

import click


@click.command("scan")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt scan is not implemented yet")
