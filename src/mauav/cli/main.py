"""Entry point of the ``mauav`` console script.

Commands are imported when they run (or show their help), so ``mauav --help``
starts no JAX: each command's module imports what it needs.
"""

import importlib
import sys

import click

from mauav import __version__
from mauav.interrupts import exit_now, ignore_interrupts, work_abandoned

COMMANDS = {
    "run": ("mauav.cli.run:run_command", "Train SAC (MA and FPA), run the planner, the generalist policy and baselines on one layout, and report them side by side."),
    "link-budget": ("mauav.cli.link_budget:link_budget_command", "Coverage radius, powers, SNR and rates of each antenna model."),
    "simulate": ("mauav.cli.simulate:simulate_command", "Evaluate a plan (actions or hover points) under the package's physics."),
    "plan": ("mauav.cli.plan:plan_command", "Plan hover points and a tour; report the mission, the lower bound and the gap."),
    "cetsp": ("mauav.cli.cetsp:cetsp_command", "Solve a close-enough TSP instance file with the planner's tour search."),
    "train": ("mauav.cli.train:train_command", "Train a learning algorithm (SAC or AC) with one antenna model (MA or FPA)."),
    "train-generalist": ("mauav.cli.generalist:train_generalist_command", "Train the one policy for every layout (random layouts, no planner data)."),
    "evaluate": ("mauav.cli.train:evaluate_command", "Deterministic evaluation of a trained run (each seed)."),
    "reproduce": ("mauav.cli.reproduce:reproduce_command", "Run the paper's experiments as independent jobs and write REPORT.md."),
    "figures": ("mauav.cli.reproduce:figures_command", "Redraw every figure and REPORT.md from saved data (never trains)."),
    "view": ("mauav.cli.view:view_command", "Write the mission viewer (one self-contained HTML page) of runs or trajectories, side by side."),
}  # fmt: skip
"""Command name -> ("module:attribute", one line for ``mauav --help``)."""

EXAMPLES = {
    "run": ["mauav run", "mauav run --sac-steps 20000 --out runs/quick"],
    "link-budget": ["mauav link-budget", "mauav link-budget --antenna fpa --set radio.xi_db=-3 --json"],
    "simulate": ["mauav plan --layout-seed 7 --save-plan plan.json && mauav simulate --plan plan.json --layout-seed 7"],
    "plan": [
        "mauav plan --layout-seed 7",
        "mauav plan --layout-seed 7 --method policy --save-trajectory mission.json",
        "mauav plan --layout-seeds 0:100 --method policy --out rows.jsonl",
        "mauav plan --layout-seed 7 --margin 2 --set scenario.position_error_m=2 --set mdp.max_steps=300 "
        "--draws 1000",
    ],
    "cetsp": ["mauav cetsp tests/data/cetsp/concentricCircles1.txt --json"],
    "train": ["mauav train --antenna ma --steps 50000 --out runs/sac-ma", "mauav train --out runs/sac-ma --resume"],
    "train-generalist": ["mauav train-generalist --antenna ma --set generalist.iterations=200 --out runs/gen"],
    "evaluate": ["mauav evaluate --run runs/sac-ma"],
    "reproduce": ["mauav reproduce trajectories --quick --out runs/fig5", "mauav reproduce --engine ray"],
    "figures": ["mauav figures --from runs/reproduce"],
    "view": [
        "mauav view runs/main",
        "mauav plan --layout-seed 7 --save-trajectory m.json && mauav view m.json",
        "mauav view planner.json policy.json runs/sac-ma --out compare.html",
    ],
}  # fmt: skip
"""Command name -> example command lines, shown at the end of its ``--help`` and in docs/commands.md."""


def example_epilog(name: str) -> str:
    """The examples of ``name`` as a help epilog (click keeps a paragraph after ``\\b`` as written)."""
    lines = EXAMPLES.get(name, [])
    return "\b\nExamples:\n" + "\n".join(f"  {line}" for line in lines) if lines else ""


class LazyCommands(click.Group):
    """The command group: commands load on first use; click's usage errors print on one line."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in COMMANDS:
            return None
        module, _, attribute = COMMANDS[name][0].partition(":")
        command = getattr(importlib.import_module(module), attribute)
        examples = example_epilog(name)
        if examples and examples not in (command.epilog or ""):
            command.epilog = f"{command.epilog}\n\n{examples}" if command.epilog else examples
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        with formatter.section("Commands"):
            formatter.write_dl([(name, short) for name, (_, short) in COMMANDS.items()])

    def main(self, *args, standalone_mode: bool = True, **kwargs):  # type: ignore[override]
        if not standalone_mode:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            try:
                code = super().main(*args, standalone_mode=False, **kwargs)
            finally:
                ignore_interrupts()  # the command is done: a late Ctrl-C must not tear the exit hooks
        except click.UsageError as err:
            where = f" (see {err.ctx.command_path} --help)" if err.ctx is not None else ""
            click.echo(f"Error: {err.format_message()}{where}", err=True)
            _exit(err.exit_code)
        except click.ClickException as err:
            err.show()
            _exit(err.exit_code)
        except click.Abort:  # Ctrl-C outside a command's own handler (loading, parsing, compiling)
            click.echo(
                "mauav: interrupted (Ctrl-C) before the command finished; "
                "files it had finished writing are kept",
                err=True,
            )
            _exit(1)
        _exit(code if isinstance(code, int) else 0)


def _exit(code: int) -> None:
    """Exit with ``code``; at once (no exit hooks) when a compiled call was abandoned on Ctrl-C and may
    still run in XLA's threads (see mauav.interrupts)."""
    if work_abandoned():
        exit_now(code)
    sys.exit(code)


@click.group(cls=LazyCommands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mauav")
def main() -> None:
    """Movable-antenna UAV data collection from backscatter sensors."""


if __name__ == "__main__":
    main()
