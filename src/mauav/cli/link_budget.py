"""``mauav link-budget``: what the chosen parameters imply for each antenna."""

from typing import TYPE_CHECKING

import click

from mauav.cli.common import (
    Config,
    InputFile,
    antenna_option,
    checked_paths,
    config_options,
    echo_json,
    friendly_errors,
    json_option,
)
from mauav.physics.antennas import ANTENNAS, antenna_names

if TYPE_CHECKING:
    from mauav.physics.link import LinkBudget


def _radius_text(lb: "LinkBudget", altitude_m: float) -> str:
    if lb.coverage_radius_m is None:
        return f"reads nothing ({lb.binding_constraint} fails even at 0 m, H = {altitude_m:g} m)"
    text = f"{lb.coverage_radius_m:.2f} ({lb.binding_constraint} binds)"
    return text if lb.contiguous else text + ", not contiguous"


def format_table(budgets: "list[LinkBudget]", config: Config, preset_label: str) -> str:
    """The human-readable link-budget table."""
    from mauav.physics.link import RATE_DISTANCES_M

    h = config.scenario.altitude_m
    rows: list[tuple[str, list[str]]] = [
        ("coverage radius [m]", [_radius_text(b, h) for b in budgets]),
        ("reader power at 0 m [dBm]", [f"{b.reader_power_at_0m_dbm:.2f}" for b in budgets]),
        ("BD power at 0 m [dBm]", [f"{b.bd_power_at_0m_dbm:.2f}" for b in budgets]),
        ("SNR at 0 m [dB]", [f"{b.snr_at_0m_db:.2f}" for b in budgets]),
        ("C4 margin at 0 m [dB]", [f"{b.c4_margin_at_0m_db:+.2f}" for b in budgets]),
        ("C5 margin at 0 m [dB]", [f"{b.c5_margin_at_0m_db:+.2f}" for b in budgets]),
    ]
    for d in RATE_DISTANCES_M:
        cells = [f"{b.rates_bps[d] / 1e6:.2f}" if b.readable[d] else "not readable" for b in budgets]
        rows.append((f"rate at {d:g} m [Mbit/s]", cells))
    rows.append(("hover power P_f(0) [W]", [f"{b.hover_power_w:.2f}" for b in budgets]))
    v = config.scenario.speed_m_s
    rows.append((f"power at v_u = {v:g} m/s [W]", [f"{b.cruise_power_w:.2f}" for b in budgets]))
    header = [f"{ANTENNAS[b.antenna].label} ({b.gain_dbi:g} dBi)" for b in budgets]
    widths = [max(len(header[i]), *(len(r[1][i]) for r in rows)) for i in range(len(budgets))]
    label_w = max(len(r[0]) for r in rows)
    lines = [
        f"Link budget: preset {preset_label}, xi = {budgets[0].xi_db:.2f} dB, "
        f"H = {h:g} m, distances horizontal",
        "  ".join([" " * label_w] + [hd.rjust(w) for hd, w in zip(header, widths, strict=True)]),
    ]
    for label, cells in rows:
        lines.append(
            "  ".join([label.ljust(label_w)] + [c.rjust(w) for c, w in zip(cells, widths, strict=True)])
        )
    return "\n".join(lines)


def format_bd_radii(radii: "dict[str, list[float | None]]", xi_db, data_mbit) -> str:
    """One row per BD: its xi, data volume and readable radius with each antenna."""
    names = list(radii)
    lines = ["", "Per BD (a layout's own xi_db and data_mbit):"]
    heads = [f"{ANTENNAS[n].label} radius [m]" for n in names]
    lines.append("  BD   xi [dB]  data [Mbit]  " + "  ".join(heads))
    for k, (xi, mbit) in enumerate(zip(xi_db, data_mbit, strict=True)):
        own = "radio" if xi is None else f"{xi:.2f}"
        cells = ["unreadable" if radii[n][k] is None else f"{radii[n][k]:.2f}" for n in names]
        row = "  ".join(c.rjust(len(h)) for c, h in zip(cells, heads, strict=True))
        lines.append(f"  {k:<4d} {own:>7s}  {mbit:11.3f}  " + row)
    return "\n".join(lines)


@click.command("link-budget")
@checked_paths(inputs={"config_file": "--config", "layout_file": "--layout"})
@config_options()
@antenna_option(extra=("all",), default="all")
@click.option(
    "--layout",
    "layout_file",
    type=InputFile(),
    default=None,
    help="Also give each BD of this layout file its readable radius (BDs may have their own xi_db).",
)
@json_option
@click.pass_context
@friendly_errors
def link_budget_command(
    ctx: click.Context, config: Config, antenna: str, layout_file: str | None, as_json: bool
) -> None:
    """Coverage radius, powers, SNR and rates of each antenna model (the MA and the FPA)."""
    import numpy as np

    from mauav.physics.link import bd_radii_m, link_budget

    antennas = list(antenna_names()) if antenna == "all" else [antenna]
    budgets = [link_budget(config, a) for a in antennas]
    label = ctx.params.get("preset_name") or "paper"
    per_bd = None
    if layout_file is not None:
        from mauav.env.layout import load_layout
        from mauav.fileio import nan_to_none
        from mauav.units import BITS_PER_MBIT

        layout = load_layout(layout_file, config.scenario)
        k = config.scenario.num_bds
        xi = np.full(k, np.nan) if layout.xi_db is None else np.asarray(layout.xi_db, np.float64)
        per_bd = {
            "xi_db": nan_to_none(xi),
            "data_mbit": (np.asarray(layout.data_bits, np.float64) / BITS_PER_MBIT).tolist(),
            "radius_m": {a: nan_to_none(bd_radii_m(config, a, xi, k)[0]) for a in antennas},
        }
    if as_json:
        doc = {"config": config.to_dict(), "antennas": {b.antenna: b.to_dict() for b in budgets}}
        if per_bd is not None:
            doc["bds"] = per_bd
        echo_json(doc)
    else:
        click.echo(format_table(budgets, config, label))
        if per_bd is not None:
            click.echo(format_bd_radii(per_bd["radius_m"], per_bd["xi_db"], per_bd["data_mbit"]))
