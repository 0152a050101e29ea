"""docs/commands.md, made from the command line itself: every command, what it is for, its usage and
examples (``python -m mauav.cli.reference > docs/commands.md``; ``tests/test_docs.py`` checks the page is
current, so the reference cannot drift from ``--help``)."""

import click

from mauav.cli.main import COMMANDS, EXAMPLES, main

PAGES = {
    "run": "reproducing.md",
    "link-budget": "physics.md",
    "simulate": "environment.md",
    "plan": "planner.md",
    "cetsp": "planner.md",
    "train": "agents.md",
    "train-generalist": "generalist.md",
    "evaluate": "agents.md",
    "reproduce": "reproducing.md",
    "figures": "reproducing.md",
    "view": "viewer.md",
}
"""Command name -> the docs page that explains it."""


def _cell(text: str) -> str:
    """``text`` safe inside a Markdown table cell (a ``|`` of a choice list would end the cell)."""
    return text.replace("|", "\\|")


def render_reference() -> str:
    """The Markdown of docs/commands.md."""
    lines = [
        "# Command reference",
        "",
        "Every `mauav` command: what it is for, its usage and examples (each command's `--help` has all",
        "of its options; this page is made from the command line by `python -m mauav.cli.reference`).",
        "",
        "| command | what it is for | more |",
        "|---|---|---|",
    ]
    for name, (_, short) in COMMANDS.items():
        page = PAGES.get(name)
        lines.append(f"| [`mauav {name}`](#mauav-{name}) | {short} | {f'[{page}]({page})' if page else ''} |")
    for name in COMMANDS:
        command = main.get_command(click.Context(main), name)
        ctx = click.Context(command, info_name=f"mauav {name}")
        usage = " ".join(command.collect_usage_pieces(ctx))
        lines += ["", f"## mauav {name}", "", COMMANDS[name][1], "", "```", f"mauav {name} {usage}", "```"]
        options = [p.get_help_record(ctx) for p in command.get_params(ctx)]
        rows = [(o, " ".join(t.split())) for o, t in filter(None, options) if not o.endswith("--help")]
        if rows:
            lines += ["", "| option | what |", "|---|---|"]
            lines += [f"| `{_cell(opts)}` | {_cell(text)} |" for opts, text in rows]
        examples = EXAMPLES.get(name, [])
        if examples:
            lines += ["", "Examples:", "", "```bash", *examples, "```"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(render_reference(), end="")
