"""The ``krlopt`` command group: the only place that prints to the user and exits.

Each command lives in ``krlopt/commands/<name>.py`` as a click command named ``command``;
they are listed here explicitly. Domain errors (:class:`krlopt.errors.KrlError`) become one
``Error: ...`` line on stderr with exit code 2; batch commands exit 1 themselves when some
inputs failed and the rest was done.
"""

from __future__ import annotations

import sys

import click

from . import __version__
from .commands import calibrate, check, diff, fk_ik, fleet, measure, optimize, revert, review, scan, simulate
from .commands._common import CommandError
from .errors import KrlError

EXIT_OK, EXIT_PARTIAL, EXIT_USAGE = 0, 1, 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT

# The docs page of each command (its --help ends with a pointer to it); one place for all of
# them. A command without an entry points at the generated reference.
DOCS_PAGES = {
    "scan": "docs/flow.md",
    "optimize": "docs/optimize.md",
    "diff": "docs/review.md",
    "review": "docs/review.md",
    "simulate": "docs/motion.md",
    "fk": "docs/cli.md",
    "ik": "docs/cli.md",
    "fleet": "docs/fleet.md",
    "measure": "docs/validation.md",
    "calibrate": "docs/calibration.md",
    "check": "docs/commissioning.md",
    "revert": "docs/commissioning.md",
}
DOCS_DEFAULT = "docs/cli.md"


class KrlGroup(click.Group):
    """The command group; turns :class:`KrlError` into :class:`CommandError` for every command,
    so tests through ``CliRunner`` see exactly what a user sees."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except KrlError as exc:
            raise CommandError(str(exc)) from None


@click.group(cls=KrlGroup, context_settings={"help_option_names": ["-h", "--help"]},
             epilog="Docs: README.md (start here), docs/cli.md (every command and option).")
@click.version_option(__version__, prog_name="krlopt")
def cli() -> None:
    """Energy-optimal via points for KUKA KRL PTP moves, without costing cycle time.

    Reads KRL programs (.src + .dat, whole controller backups), simulates the flagged PTP
    moves (';@krlopt' above a motion) as the controller executes them (rigid-body dynamics
    and joint friction), adds one optimised via point per move within its time budget
    (--time-tolerance, or the move's slack) and every limit, and reports the energy saved.
    """


for _command in (
    scan.command,
    optimize.command,
    diff.command,
    review.command,
    simulate.command,
    fk_ik.fk_command,
    fk_ik.ik_command,
    fleet.command,
    measure.command,
    revert.command,
    check.command,
    calibrate.command,
):
    cli.add_command(_command)


def docs_page(name: str) -> str:
    """The docs page a command's ``--help`` points at (:data:`DOCS_PAGES`)."""
    return DOCS_PAGES.get(name, DOCS_DEFAULT)


for _name, _command in cli.commands.items():
    _command.epilog = "\n\n".join(x for x in (_command.epilog, f"Docs: {docs_page(_name)}") if x)


def main(argv: list[str] | None = None) -> None:
    """Console entry point: run the group, turn krlopt's errors into one line and exit 2."""
    try:
        # without standalone mode click *returns* the code of ctx.exit()/Exit(n)
        rc = cli.main(args=argv, prog_name="krlopt", standalone_mode=False)
    except click.exceptions.Abort as exc:
        if isinstance(exc.__cause__, KeyboardInterrupt):  # click turns Ctrl-C into Abort
            _interrupted()
        click.echo("Error: aborted", err=True)
        sys.exit(EXIT_USAGE)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except KrlError as exc:
        click.echo(f"Error: {exc}", err=True)
        sys.exit(EXIT_USAGE)
    except KeyboardInterrupt:  # raised outside click's own handling
        _interrupted()
    except BrokenPipeError:
        sys.exit(0)
    sys.exit(rc if isinstance(rc, int) else EXIT_OK)


def _interrupted() -> None:
    """Ctrl-C: say so and exit 128 + SIGINT, as shells do (an output folder being written keeps
    its ``.krlopt-incomplete`` marker; the next run completes it)."""
    click.echo("Error: interrupted", err=True)
    sys.exit(EXIT_INTERRUPTED)


if __name__ == "__main__":  # pragma: no cover
    main()
