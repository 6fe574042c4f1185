"""`krlopt fleet` (placeholder until its issue lands)."""

import click


@click.command("fleet")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt fleet is not implemented yet")
