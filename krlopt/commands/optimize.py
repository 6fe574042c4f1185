"""`krlopt optimize` (placeholder until its issue lands)."""

import click


@click.command("optimize")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt optimize is not implemented yet")
