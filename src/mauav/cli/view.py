"""``mauav view``: the mission viewer, one self-contained HTML file."""

from pathlib import Path

import click

from mauav.cli.common import NonEmptyPath, UserError, checked_paths, friendly_errors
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
@checked_paths(inputs={"sources": "SOURCE"}, outputs={"out": "--out"})
@click.argument("sources", metavar="SOURCE...", nargs=-1, required=True, type=NonEmptyPath(path_type=Path))
@click.option(
    "--out",
    type=NonEmptyPath(dir_okay=False, path_type=Path),
    default=None,
    help="HTML file to write (default: SOURCE/mission.html, or SOURCE with .html for a file; "
    "needed with several sources).",
)
@friendly_errors
def view_command(sources: tuple[Path, ...], out: Path | None) -> None:
    """Write the mission viewer of one or more SOURCEs: runs, reproductions, training runs or saved
    trajectories, every mission on one page (side by side, and one at a time on the map).

    A SOURCE is a `mauav run` or `mauav reproduce` output directory, a training run
    directory (after `mauav evaluate`) or its evaluation.json, or a file written
    by `mauav simulate --save-trajectory` or `mauav plan --save-trajectory`. Give
    several (e.g. the planner's, the policy's and a SAC run's missions of one
    layout) to compare them; the page says when they are not on one layout. It
    opens offline from disk: map, hover points, MA turns, a step slider and play
    button, time and energy by part, every method's totals.
    """
    from mauav.reports.missions import load_missions, source_notes
    from mauav.reports.viewer import render_html

    if out is None and len(sources) > 1:
        raise UserError(f"{len(sources)} sources make one page: give it a name with --out PAGE.html")
    out = out or default_output(sources[0])
    # the page may go in a source folder, but never over a file of it
    inside = {}
    for source in sources:
        if source.is_dir():
            for f in _files_of(source):
                if f.suffix != ".html":
                    owner = "SOURCE" if len(sources) == 1 else f"SOURCE {source}"
                    inside[f"{owner}'s {f.relative_to(source)}"] = f
    named = {"SOURCE": sources[0]} if len(sources) == 1 else {f"SOURCE {s}": s for s in sources}
    check_paths({"--out": out}, {**named, **inside})
    ensure_writable_dir(Path(out).resolve().parent)
    missions, notes = [], []
    for source in sources:
        missions += load_missions(source)
        notes += source_notes(source)
    title = f"mauav: {', '.join(m.method for m in missions)}"
    write_text_atomic(out, render_html(missions, title, notes))
    for note in notes:
        click.echo(f"warning: {note}", err=True)
    click.echo(f"{len(missions)} mission(s) -> {out}")
