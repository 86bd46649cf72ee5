"""The ``skyroute`` program: the top-level group and its command groups, one module each.

The CLI parses, calls the library and prints. Errors caused by input are printed as one line
(``error: ...``) without a traceback and exit with code 2.
"""

from __future__ import annotations

import click

from skyroute.cli._errors import ErrorGroup
from skyroute.cli._errors import run as run_cli
from skyroute.cli.batch import batch_cmd
from skyroute.cli.crosscheck import crosscheck
from skyroute.cli.energy import energy
from skyroute.cli.energy_table import table_command
from skyroute.cli.experiment import experiment_cmd
from skyroute.cli.export import export
from skyroute.cli.network import network
from skyroute.cli.plan import plan_cmd
from skyroute.cli.serve import serve
from skyroute.cli.sweep import sweep_cmd
from skyroute.cli.token import token


@click.group(cls=ErrorGroup)
@click.version_option(package_name="skyroute")
@click.option(
    "--debug",
    is_flag=True,
    expose_value=False,
    help="On an unexpected error print the traceback; list every problem of an input file "
    "(may be given anywhere on the command line).",
)
def main() -> None:
    """Plan drone deliveries over skyway networks of rooftop recharging stations."""


main.add_command(network)
main.add_command(plan_cmd)
main.add_command(batch_cmd)
main.add_command(experiment_cmd)
energy.add_command(table_command)
main.add_command(energy)
main.add_command(sweep_cmd)
main.add_command(export)
main.add_command(crosscheck)
main.add_command(serve)
main.add_command(token)


def run() -> None:
    """Entry point of the ``skyroute`` program."""
    run_cli(main)


if __name__ == "__main__":  # pragma: no cover
    run()
