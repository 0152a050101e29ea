"""Entry point of the ``mauav`` console script."""

import sys

import click

from mauav import __version__
from mauav.cli.link_budget import link_budget_command
from mauav.cli.plan import plan_command
from mauav.cli.reproduce import figures_command, reproduce_command
from mauav.cli.run import run_command
from mauav.cli.simulate import simulate_command
from mauav.cli.train import evaluate_command, train_command
from mauav.cli.view import view_command


class OneLineErrors(click.Group):
    """The command group, with click's own usage errors on one line too (usage hint folded in)."""

    def main(self, *args, standalone_mode: bool = True, **kwargs):  # type: ignore[override]
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            code = super().main(*args, standalone_mode=False, **kwargs)
        except click.UsageError as err:
            where = f" (see {err.ctx.command_path} --help)" if err.ctx is not None else ""
            click.echo(f"Error: {err.format_message()}{where}", err=True)
            sys.exit(err.exit_code)
        except click.ClickException as err:
            err.show()
            sys.exit(err.exit_code)
        except click.Abort:
            click.echo("Aborted!", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


@click.group(cls=OneLineErrors, context_settings={"help_option_names": ["-h", "--help"]})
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
