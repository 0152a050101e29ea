"""``mauav view``: the mission viewer, one self-contained HTML file."""

from pathlib import Path

import click

from mauav.cli.common import NonEmptyPath, checked_paths, friendly_errors
from mauav.fileio import check_paths, ensure_writable_dir, write_text_atomic


def _files_of(folder: Path, most: int = 100_000) -> list[Path]:
    """The files in ``folder`` and below (at most ``most``: a run folder holds a few hundred)."""
    out = []
    for path in folder.rglob("*"):
        if path.is_file():
            out.append(path)
            if len(out) >= most:
                break
    return out


def default_output(source: Path) -> Path:
    """``SOURCE/mission.html`` for a directory, ``SOURCE`` with ``.html`` for a file."""
    return source / "mission.html" if source.is_dir() else source.with_suffix(".html")


@click.command("view")
@checked_paths(inputs={"source": "SOURCE"}, outputs={"out": "--out"})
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
    # the page may go in the source folder, but never over a file of it
    inside = _files_of(source) if source.is_dir() else []
    check_paths(
        {"--out": out},
        {"SOURCE": source, **{f"SOURCE's {f.relative_to(source)}": f for f in inside if f.suffix != ".html"}},
    )
    ensure_writable_dir(Path(out).resolve().parent)
    missions = load_missions(source)
    notes = source_notes(source)
    title = f"mauav: {', '.join(m.method for m in missions)}"
    write_text_atomic(out, render_html(missions, title, notes))
    for note in notes:
        click.echo(f"warning: {note}", err=True)
    click.echo(f"{len(missions)} mission(s) -> {out}")
