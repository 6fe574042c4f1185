"""`krlopt fk` / `krlopt ik` (placeholder until its issue lands)."""

import click


@click.command("fk")
def fk_command() -> None:
    """Not implemented yet."""
    raise click.ClickException("not implemented yet")


@click.command("ik")
def ik_command() -> None:
    """Not implemented yet."""
    raise click.ClickException("not implemented yet")
