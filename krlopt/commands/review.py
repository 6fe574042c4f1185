"""`krlopt review` (placeholder until its issue lands)."""

import click


@click.command("review")
def command() -> None:
    """Not implemented yet."""
    raise click.ClickException("krlopt review is not implemented yet")
