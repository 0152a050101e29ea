"""Entry point of the ``mauav`` console script."""

import click

from mauav import __version__
from mauav.cli.link_budget import link_budget_command
from mauav.cli.plan import plan_command
from mauav.cli.reproduce import figures_command, reproduce_command
from mauav.cli.run import run_command
from mauav.cli.simulate import simulate_command
from mauav.cli.train import evaluate_command, train_command
from mauav.cli.view import view_command


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mauav")
def main() -> None:
    """Movable-antenna UAV data collection from backscatter sensors."""


main.add_command(run_command)
main.add_command(link_budget_command)
main.add_command(simulate_command)
main.add_command(plan_command)
main.add_command(train_command)
main.add_command(evaluate_command)
main.add_command(reproduce_command)
main.add_command(figures_command)
main.add_command(view_command)

if __name__ == "__main__":
    main()
