"""``mauav cetsp``: the planner's tour search as a close-enough TSP solver for an instance file."""

import click

from mauav.cli.common import (
    InputFile,
    NonEmptyPath,
    Seconds,
    UserError,
    checked_paths,
    echo_json,
    friendly_errors,
    json_option,
    quiet_option,
)


class Point(click.ParamType):
    """A point ``X,Y`` (two finite numbers), checked when the command line is parsed."""

    name = "x,y"

    def convert(self, value, param, ctx):
        import math

        if isinstance(value, tuple):
            return value
        parts = str(value).replace(" ", "").split(",")
        try:
            x, y = (float(p) for p in parts)
        except ValueError:
            self.fail(f"{value!r} is not a point: give X,Y (two numbers)", param, ctx)
        if not (math.isfinite(x) and math.isfinite(y)):
            self.fail(f"{value!r} is invalid: the coordinates must be finite", param, ctx)
        return (x, y)


@click.command("cetsp")
@checked_paths(inputs={"instance": "INSTANCE"}, outputs={"out": "--out", "plot": "--plot"})
@click.argument("instance", type=InputFile())
@click.option(
    "--depot", type=Point(), default=None, help="The depot X,Y (default: the file's '//Depot is' line)."
)
@click.option(
    "--open", "open_tour", is_flag=True, help="An open tour: it ends at its last disc, not the depot."
)
@click.option(
    "--time-limit",
    type=Seconds(0.0, 86400.0, low_open=True),
    default=None,
    help="Bound the search by the clock instead: seconds (with --max-rounds, whichever ends first).",
)
@click.option(
    "--max-rounds",
    type=click.IntRange(0, 10**7),
    default=None,
    help="Rounds of the iterated local search, a bound by work: the same tour under any load (default: "
    "9,000 / N, 20 to 150, below 250 searched discs, else 110 (300 / N)^1.5, at least 10).",
)
@click.option(
    "--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True, help="Seed of the search."
)
@click.option(
    "--out", type=NonEmptyPath(dir_okay=False), default=None, help="Write the tour as JSON here too."
)
@click.option(
    "--plot",
    type=NonEmptyPath(dir_okay=False),
    default=None,
    help="Draw the tour (discs, depot, visits and path) to this .png or .svg file.",
)
@quiet_option
@json_option
@friendly_errors
def cetsp_command(
    instance, depot, open_tour, time_limit, max_rounds, seed, out, plot, quiet, as_json
) -> None:
    """Solve a close-enough TSP instance: a short tour from the depot touching every disc.

    INSTANCE is a text file with one disc per line, 'x y z radius demand'
    (the format of Mennell's benchmark instances; z and the demand are
    ignored, '//' starts a comment). The tour is closed (back to the depot)
    unless --open is given; its length is the JSON key 'length'. In the JSON, 'order' lists every disc
    once, by its 0-based line in the file (comments and blank lines not counted), in the order the tour
    touches them, and 'visits' the point [x, y] where the tour touches each, in the same (tour) order.
    """
    import sys

    if plot is not None and not str(plot).lower().endswith((".png", ".svg")):
        raise UserError(f"--plot {plot!r}: give a .png or .svg file")
    from mauav.fileio import write_json_atomic
    from mauav.planners.cetsp_solver import (
        default_rounds,
        dominated_discs,
        read_instance,
        solve_close_enough_tour,
    )

    inst = read_instance(instance, depot)
    if inst.depot is None:
        raise UserError(f"instance file {instance!r} names no depot: give --depot X,Y")
    if not (quiet or as_json) and sys.stderr.isatty():
        if max_rounds is not None:
            bound = f"{max_rounds} rounds" + ("" if time_limit is None else f" or {time_limit:g} s")
        elif time_limit is not None:
            bound = f"{time_limit:g} s"
        else:
            bound = f"{default_rounds(int((dominated_discs(inst.centres, inst.radii) < 0).sum()))} rounds"
        click.echo(f"{inst.name}: {inst.size} discs, compiling, then searching for {bound} ...", err=True)
    tour = solve_close_enough_tour(
        inst.centres, inst.radii, inst.depot, not open_tour, time_limit, seed, max_rounds=max_rounds
    )
    result = {
        "instance": inst.name,
        "discs": inst.size,
        "depot": [float(v) for v in inst.depot],
        **tour.to_dict(),
    }
    if out is not None:
        write_json_atomic(out, result)
    if plot is not None:
        from pathlib import Path

        from mauav.reports.plots import plot_close_enough_tour

        kind = "closed" if tour.closed else "open"
        title = f"{inst.name}: {inst.size} discs, {kind} tour of length {tour.length:.3f}"
        plot_close_enough_tour(
            inst.centres[tour.order],
            inst.radii[tour.order],
            inst.depot,
            tour.visits_xy,
            tour.closed,
            title,
            Path(plot),
        )
    if as_json:
        echo_json(result)
        return
    kind = "closed" if tour.closed else "open"
    click.echo(
        f"{inst.name}: {inst.size} discs ({tour.searched} after removing dominated ones), "
        f"{kind} tour from ({inst.depot[0]:g}, {inst.depot[1]:g})\n"
        f"length {tour.length:.3f}, found in {tour.solve_time_s:.1f} s"
    )
