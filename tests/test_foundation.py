"""The package frame: resources found, CLI answers --version/--help for every command."""

from click.testing import CliRunner

from krlopt import __version__, resources
from krlopt.cli import cli

COMMANDS = ["scan", "optimize", "diff", "review", "simulate", "fk", "ik", "fleet", "measure"]


def test_data_folders_are_found():
    for name in ("grammars", "templates", "robots"):
        assert resources.data_dir(name).is_dir()
    assert (resources.robot_dir() / "kr210-r2700-2.toml").is_file()


def test_version():
    result = CliRunner().invoke(cli, ["--version"])
    assert result.exit_code == 0
    assert __version__ in result.output


def test_every_contract_command_has_help():
    runner = CliRunner()
    for name in COMMANDS:
        result = runner.invoke(cli, [name, "--help"])
        assert result.exit_code == 0, (name, result.output)
        assert "Usage:" in result.output
