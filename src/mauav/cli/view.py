"""``mauav view``: the mission viewer, one self-contained HTML file."""

from pathlib import Path

import click

from mauav.cli.common import NonEmptyPath, check_output_file, friendly_errors
from mauav.fileio import write_text_atomic


def default_output(source: Path) -> Path:
    """``SOURCE/mission.html`` for a directory, ``SOURCE`` with ``.html`` for a file."""
    return source / "mission.html" if source.is_dir() else source.with_suffix(".html")


@click.command("view")
@click.argument("source", type=NonEmptyPath(path_type=Path))
@click.option(
    "--out",
    type=NonEmptyPath(dir_okay=False, path_type=Path),
    default=None,
    help="HTML file to write (default: SOURCE/mission.html, or SOURCE with .html for a file).",
)
@friendly_errors
def view_command(source: Path, out: Path | None) -> None:
    """Write the mission viewer of SOURCE: a run, a reproduction, a training run or a saved trajectory.

    SOURCE is a `mauav run` or `mauav reproduce` output directory, a training run
    directory (after `mauav evaluate`) or its evaluation.json, or a file written
    by `mauav simulate --save-trajectory` or `mauav plan --save-trajectory`. The
    page opens offline from disk: map, hover points, MA turns, a step slider
    and play button, time and energy by part, every method's totals.
    """
    from mauav.reports.missions import load_missions, source_notes
    from mauav.reports.viewer import render_html

    out = out or default_output(source)
    inputs = (
        [
            source,
            *(
                source / n
                for n in ("trajectories.json", "results.json", "evaluation.json", "manifest.json", "run.json")
            ),
        ]
        if source.is_dir()
        else [source]
    )
    check_output_file(str(out), [str(i) for i in inputs])
    missions = load_missions(source)
    notes = source_notes(source)
    title = f"mauav: {', '.join(m.method for m in missions)}"
    write_text_atomic(out, render_html(missions, title, notes))
    for note in notes:
        click.echo(f"warning: {note}", err=True)
    click.echo(f"{len(missions)} mission(s) -> {out}")
