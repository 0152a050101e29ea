"""The mission viewer: one self-contained HTML page (inline SVG, CSS and JS; nothing loaded from anywhere).

The page draws the L x L square to scale with, for each method:

- the BDs, coloured by the step that read them (a colour bar), unread ones
  ringed in red;
- the hover points (steps that read at least one BD), numbered in order, and
  the path;
- for a steerable antenna (the MA), at each hover point the initial pointing
  (dashed) and the order in which it turned to its BDs (numbered arrows);
- the readable-region circle of the antenna around the selected hover point.

A step slider and a play button move the UAV along the mission; beside the
map, the mission time accumulates by part (flying, turning, reading) and the
energy by part (flight, hover, communication, MA); every hover point shows its
step's numbers on hover; a table holds every method's totals, and a click on
a row (or a button) switches the method. ``#method=N&step=S`` in the address
opens a given method and step.

Stable DOM hooks: each method is ``g.method[data-method]``; in it each BD is
``.bd[data-read-step]`` (1-based step, -1 if never read), each hover point
``.hover-point[data-step]`` and the path ``path.path[data-method]``; the UAV
marker is ``#uav`` and the slider ``#step``.

Everything is drawn once; the slider only toggles classes and moves a few
elements, so K = 200 with 100+ hover points stays smooth.
"""

import base64
import hashlib
import html
import json
import math
from typing import Any

import numpy as np

from mauav.physics.antennas import ANTENNAS
from mauav.physics.parts import ENERGY_LABELS, ENERGY_PARTS
from mauav.reports.missions import Mission

TIME_PARTS = (("fly_time_s", "flying"), ("ma_time_s", "turning"), ("read_time_s", "reading"))
ENERGY_NAMES = tuple(ENERGY_LABELS[p] for p in ENERGY_PARTS)
"""The energy parts as the page names them, in the order of the [T, 4] ``energy_j`` arrays."""
_VIRIDIS = (
    "#440154", "#482878", "#3e4989", "#31688e", "#26828e",
    "#1f9e89", "#35b779", "#6ece58", "#b5de2b", "#fde725",
)  # fmt: skip


def _colour(fraction: float) -> str:
    """Viridis at ``fraction`` in [0, 1], by linear interpolation of ten stops."""
    x = min(max(fraction, 0.0), 1.0) * (len(_VIRIDIS) - 1)
    i = min(int(x), len(_VIRIDIS) - 2)
    a = np.array([int(_VIRIDIS[i][j : j + 2], 16) for j in (1, 3, 5)])
    b = np.array([int(_VIRIDIS[i + 1][j : j + 2], 16) for j in (1, 3, 5)])
    r, g, bl = np.rint(a + (b - a) * (x - i)).astype(int)
    return f"#{r:02x}{g:02x}{bl:02x}"


MAX_COORDINATE_M = 1e7
"""The largest coordinate [m] a page draws (10,000 km); beyond it a source is refused as corrupt."""


class ViewerInputError(ValueError):
    """A mission cannot be drawn (no steps, a non-finite or absurd number): one line naming the field."""


def _numbers(mission: Mission, key: str, bound: float | None = None) -> np.ndarray:
    try:
        values = np.asarray(mission.trajectory[key], float)
    except (TypeError, ValueError):
        raise ViewerInputError(
            f"{mission.method!r}: trajectory field {key!r} is not an array of numbers"
        ) from None
    if not np.isfinite(values).all():
        raise ViewerInputError(f"{mission.method!r}: trajectory field {key!r} holds a non-finite number")
    if bound is not None and values.size and np.abs(values).max() > bound:
        raise ViewerInputError(
            f"{mission.method!r}: trajectory field {key!r} holds {np.abs(values).max():g}, beyond "
            f"{bound:g} m: not a mission in an area"
        )
    return values


def _shape(mission: Mission, key: str, values: np.ndarray, want: tuple[int, ...], meaning: str) -> None:
    if values.shape != want:
        raise ViewerInputError(
            f"{mission.method!r}: trajectory field {key!r} has shape {list(values.shape)}, expected "
            f"{list(want)} ({meaning})"
        )


def check_mission(mission: Mission) -> None:
    """Refuse a mission the page cannot draw (one :class:`ViewerInputError` line naming the field):
    a non-finite or absurd number, or fields whose shapes disagree (T steps, K BDs)."""
    positions = _numbers(mission, "positions_m", MAX_COORDINATE_M)
    if positions.ndim != 2 or positions.shape[0] == 0 or positions.shape[1] != 2:
        raise ViewerInputError(
            f"{mission.method!r}: trajectory field 'positions_m' must be a non-empty list of [x, y] points"
        )
    steps = positions.shape[0] - 1
    bds = _numbers(mission, "bd_xy_m", MAX_COORDINATE_M)
    if bds.ndim != 2 or bds.shape[1:] != (2,):
        raise ViewerInputError(
            f"{mission.method!r}: trajectory field 'bd_xy_m' must be a list of [x, y] points"
        )
    k = bds.shape[0]
    per_step = "one row per step, T = len(positions_m) - 1"
    _shape(
        mission,
        "served",
        _numbers(mission, "served").reshape(-1) if steps * k == 0 else _numbers(mission, "served"),
        (steps, k) if steps * k else (0,),
        f"{per_step}, one column per BD",
    )
    for key in ("distance_m", *(k_ for k_, _ in TIME_PARTS)):
        _shape(mission, key, _numbers(mission, key), (steps,), "one value per step")
    energy = _numbers(mission, "energy_j")
    _shape(
        mission,
        "energy_j",
        energy,
        (steps, 4) if steps else energy.shape,
        f"{per_step}: {', '.join(ENERGY_NAMES)}",
    )
    if "sequence" in mission.trajectory and steps * k:
        _shape(
            mission, "sequence", _numbers(mission, "sequence"), (steps, k), f"{per_step}, one column per BD"
        )
    if "pointing_rad" in mission.trajectory and steps:
        _shape(
            mission, "pointing_rad", _numbers(mission, "pointing_rad"), (steps, 2), f"{per_step}: theta, phi"
        )
    if "nominal_bd_xy_m" in mission.trajectory:  # one Monte Carlo draw: where the UAV thought the BDs were
        _shape(
            mission,
            "nominal_bd_xy_m",
            _numbers(mission, "nominal_bd_xy_m", MAX_COORDINATE_M),
            (k, 2),
            "the nominal [x, y] of each BD",
        )
    if "failed_reads" in mission.trajectory:
        failed = (
            _numbers(mission, "failed_reads").reshape(-1, 2) if mission.trajectory["failed_reads"] else []
        )
        for step, bd in failed:
            if not (step == int(step) and bd == int(bd) and 1 <= step <= steps and 0 <= bd < k):
                raise ViewerInputError(
                    f"{mission.method!r}: trajectory field 'failed_reads' must hold [step, BD] pairs with "
                    f"1 <= step <= {steps} and 0 <= BD < {k}"
                )
    if "end_xy_m" in mission.trajectory:
        _shape(
            mission, "end_xy_m", _numbers(mission, "end_xy_m", MAX_COORDINATE_M), (2,), "where the UAV ends"
        )
    if not (math.isfinite(mission.side_m) and 0 < mission.side_m <= MAX_COORDINATE_M):
        raise ViewerInputError(f"{mission.method!r}: the area side {mission.side_m!r} m cannot be drawn")


def mission_data(mission: Mission) -> dict[str, Any]:
    """The per-step numbers the page's script reads (steps are 1-based; -1: never read)."""
    check_mission(mission)
    t = mission.trajectory
    served = np.asarray(t["served"], bool).reshape(-1, len(t["bd_xy_m"]))
    steps = len(served)
    read_at = (
        np.where(served.any(axis=0), served.argmax(axis=0) + 1, -1)
        if steps
        else -np.ones(len(t["bd_xy_m"]), int)
    )
    energy = np.asarray(t["energy_j"], float).reshape(-1, 4)
    sequence = np.asarray(t.get("sequence", -np.ones_like(served, int)), int).reshape(served.shape)
    pointing = np.asarray(t.get("pointing_rad", np.zeros((steps, 2))), float).reshape(-1, 2)
    hover = [s + 1 for s in range(steps) if served[s].any()]
    return {
        "method": mission.method,
        "antenna": mission.antenna,
        "antenna_label": ANTENNAS[mission.antenna].label,
        "steerable": ANTENNAS[mission.antenna].steerable,
        "side_m": mission.side_m,
        "radius_m": mission.readable_radius_m,
        "positions": np.round(np.asarray(t["positions_m"], float), 3).tolist(),
        "end": np.round(np.asarray(t.get("end_xy_m", t["positions_m"][-1]), float), 3).tolist(),
        "bd_radii": mission.bd_radii_m,
        "bds": np.round(np.asarray(t["bd_xy_m"], float), 3).tolist(),
        "read_step": read_at.astype(int).tolist(),
        "hover_steps": hover,
        "served": [np.flatnonzero(row).tolist() for row in served],
        "sequence": [[int(k) for k in row if k >= 0] for row in sequence],
        "pointing": np.round(pointing, 5).tolist(),
        "distance": np.round(np.asarray(t["distance_m"], float), 4).tolist(),
        "time": {key: np.round(np.asarray(t[key], float), 6).tolist() for key, _ in TIME_PARTS},
        "energy": np.round(energy, 4).tolist(),
        "all_read": bool((read_at > 0).all()),
        "nominal_bds": np.round(np.asarray(t["nominal_bd_xy_m"], float), 3).tolist()
        if "nominal_bd_xy_m" in t
        else None,
        "failed": [[int(a), int(b)] for a, b in t.get("failed_reads", [])],
    }


def _totals(data: dict[str, Any]) -> dict[str, float]:
    time = {label: float(sum(data["time"][key])) for key, label in TIME_PARTS}
    energy = np.asarray(data["energy"], float).reshape(-1, 4).sum(axis=0)
    return {
        "mission": sum(time.values()),
        **time,
        "energy": float(energy.sum()),
        **{part: float(e) for part, e in zip(ENERGY_NAMES, energy, strict=True)},
        "distance": float(sum(data["distance"])),
        "hover_points": len(data["hover_steps"]),
    }


def _svg_method(index: int, data: dict[str, Any], side: float) -> str:
    """The static SVG of one method: path, BDs, hover points, turn arrows (hidden until selected)."""
    esc = html.escape(data["method"], quote=True)
    y = lambda v: side - v  # noqa: E731  (SVG y runs down)
    pos = data["positions"]
    steps = max(len(pos) - 1, 1)
    unit = side / 200.0
    parts = [
        f'<g class="method" data-method="{esc}" data-index="{index}"'
        + (' style="display:none"' if index else "")
        + ">"
    ]
    d = " ".join(f"{'M' if i == 0 else 'L'}{x:.2f},{y(yy):.2f}" for i, (x, yy) in enumerate(pos))
    parts.append(f'<path class="path" data-method="{esc}" d="{d}"/>')
    end = data["end"]
    if math.dist(end, pos[-1]) > 1e-6:  # the flight home after the last read (return to base)
        parts.append(
            f'<path class="path-home" d="M{pos[-1][0]:.2f},{y(pos[-1][1]):.2f} L{end[0]:.2f},{y(end[1]):.2f}">'
            "<title>flight home after the last read</title></path>"
        )
    for (bx, by), radius in zip(data["bds"], data["bd_radii"] or [], strict=False):
        if radius is not None and radius != data["radius_m"]:  # a BD with its own xi: its own reach
            parts.append(
                f'<circle class="bd-reach" cx="{bx:.2f}" cy="{y(by):.2f}" r="{radius:.2f}">'
                f"<title>this BD is readable within {radius:.1f} m (its own xi)</title></circle>"
            )
    parts.append(f'<path class="path-done" d="M{pos[0][0]:.2f},{y(pos[0][1]):.2f}"/>')
    # turn arrows: initial pointing (dashed) and the BDs in the order the antenna turned to them
    if data["steerable"]:
        reach = 0.6 * (data["radius_m"] or 20.0)
        for s in data["hover_steps"]:
            hx, hy = pos[s]
            theta0, phi0 = data["pointing"][s - 1] if data["pointing"] else (0.0, 0.0)
            px, py = hx + reach * math.cos(phi0), hy + reach * math.sin(phi0)
            arrows = [
                f'<line class="pointing" x1="{hx:.2f}" y1="{y(hy):.2f}" x2="{px:.2f}" y2="{y(py):.2f}" '
                f'marker-end="url(#arrow-pointing)"><title>initial pointing: azimuth '
                f"{math.degrees(phi0):.1f} deg, elevation {math.degrees(theta0):.1f} deg</title></line>"
            ]
            for n, k in enumerate(data["sequence"][s - 1], start=1):
                bx, by = data["bds"][k]
                mx, my = hx + 0.72 * (bx - hx), hy + 0.72 * (by - hy)
                arrows.append(
                    f'<line class="turn" x1="{hx:.2f}" y1="{y(hy):.2f}" x2="{bx:.2f}" y2="{y(by):.2f}" '
                    f'marker-end="url(#arrow-turn)"/><text class="turn-order" x="{mx:.2f}" y="{y(my):.2f}">{n}</text>'
                )
            parts.append(f'<g class="turns" data-step="{s}">{"".join(arrows)}</g>')
    if data["nominal_bds"] is not None:  # one Monte Carlo draw: the nominal position and the error
        half = 1.8 * unit
        for k, ((nx, ny), (bx, by)) in enumerate(zip(data["nominal_bds"], data["bds"], strict=True)):
            parts.append(
                f'<line class="bd-error" x1="{nx:.2f}" y1="{y(ny):.2f}" x2="{bx:.2f}" y2="{y(by):.2f}"/>'
                f'<rect class="bd-nominal" x="{nx - half:.2f}" y="{y(ny) - half:.2f}" width="{2 * half:.2f}" '
                f'height="{2 * half:.2f}"><title>BD {k}: nominal position (what the UAV knew), '
                f"{math.dist((nx, ny), (bx, by)):.2f} m from the true one</title></rect>"
            )
    for step, k in data["failed"]:  # a read that was expected and failed
        hx, hy = pos[step]
        bx, by = data["bds"][k]
        parts.append(
            f'<line class="failed-read" data-step="{step}" x1="{hx:.2f}" y1="{y(hy):.2f}" x2="{bx:.2f}" '
            f'y2="{y(by):.2f}"><title>step {step}: the read of BD {k} failed</title></line>'
        )
    for k, ((bx, by), r) in enumerate(zip(data["bds"], data["read_step"], strict=True)):
        if r > 0:
            fill = _colour((r - 1) / max(steps - 1, 1))
            tip = f"BD {k}: read at step {r}"
            parts.append(
                f'<circle class="bd" data-index="{k}" data-read-step="{r}" cx="{bx:.2f}" cy="{y(by):.2f}" '
                f'r="{2.2 * unit:.2f}" fill="{fill}"><title>{tip}</title></circle>'
            )
        else:
            parts.append(
                f'<circle class="bd unread" data-index="{k}" data-read-step="-1" cx="{bx:.2f}" cy="{y(by):.2f}" '
                f'r="{2.6 * unit:.2f}"><title>BD {k}: never read</title></circle>'
            )
    font = 6.0 * unit
    spots = place_labels(
        [(pos[s][0], y(pos[s][1])) for s in data["hover_steps"]],
        [str(n) for n in range(1, len(data["hover_steps"]) + 1)],
        font,
    )
    for n, s in enumerate(data["hover_steps"], start=1):
        hx, hy = pos[s]
        lx, ly = spots[n - 1]
        fly, ma, rd = (data["time"][key][s - 1] for key, _ in TIME_PARTS)
        e = data["energy"][s - 1]
        tip = (
            f"hover point {n}, step {s}: flew {data['distance'][s - 1]:.1f} m in {fly:.2f} s; "
            f"turned {ma:.3f} s; read {len(data['served'][s - 1])} BD(s) in {rd:.4f} s; "
            f"energy {sum(e):.1f} J ("
            + ", ".join(f"{name} {v:.{d}f}" for name, v, d in zip(ENERGY_NAMES, e, (1, 1, 3, 2), strict=True))
            + ")"
        )
        parts.append(
            f'<g class="hover-point" data-step="{s}" data-order="{n}"><circle cx="{hx:.2f}" cy="{y(hy):.2f}" '
            f'r="{2.8 * unit:.2f}"/><text x="{lx:.2f}" y="{ly:.2f}">{n}</text>'
            f"<title>{html.escape(tip)}</title></g>"
        )
    parts.append("</g>")
    return "".join(parts)


def nice_tick_step(side: float, most: int = 8) -> float:
    """A round tick spacing [m] (1, 2 or 5 times a power of ten) that puts at most ``most`` ticks on ``side``."""
    raw = side / most
    power = 10 ** math.floor(math.log10(raw)) if raw > 0 else 1.0
    return next(m * power for m in (1, 2, 5, 10) if m * power >= raw)


def _ticks_svg(side: float, pad: float, unit: float) -> str:
    """Tick marks and labels in metres along the bottom and the left edge of the area."""
    step = nice_tick_step(side)
    count = math.floor(side / step + 1e-9)
    digits = 0 if step >= 1 else math.ceil(-math.log10(step))
    out = ['<g class="ticks">']
    for i in range(count + 1):
        v = i * step
        label = f"{v:.{digits}f}"
        out.append(
            f'<line class="tick" x1="{v:.3f}" y1="{side:.3f}" x2="{v:.3f}" y2="{side + 1.8 * unit:.3f}"/>'
            f'<text class="tick-label" x="{v:.3f}" y="{side + 0.75 * pad:.3f}" text-anchor="middle">{label}</text>'
            f'<line class="tick" x1="0" y1="{side - v:.3f}" x2="{-1.8 * unit:.3f}" y2="{side - v:.3f}"/>'
            f'<text class="tick-label" x="{-0.25 * pad:.3f}" y="{side - v + 2 * unit:.3f}" text-anchor="end">{label}</text>'
        )
    out.append(
        f'<text class="axis" x="{side:.3f}" y="{side + 1.6 * pad:.3f}" text-anchor="end">x [m]</text>'
        f'<text class="axis" x="{-0.95 * pad:.3f}" y="{-0.3 * pad:.3f}">y [m]</text></g>'
    )
    return "".join(out)


def place_labels(
    points: list[tuple[float, float]], texts: list[str], size: float
) -> list[tuple[float, float]]:
    """Where to write each point's label (SVG coordinates, y down) so that no two labels overlap and no
    label covers a point: each tries eight spots around its point, nearest first, and takes the first
    that is free (else the one that overlaps least). ``size`` is the font size; returns the text origins
    (left baseline). A label's box is the browser's text box: 0.65 size a character, from 0.95 size above
    the baseline to 0.3 below it (the font's descent: a box that stopped at the baseline let two labels,
    one above the other, overlap by their descents)."""
    width = lambda t: 0.65 * size * max(len(t), 1)  # noqa: E731
    above, below = 0.95 * size, 0.3 * size
    boxes: list[tuple[float, float, float, float]] = []
    dots = [(x - 0.5 * size, y - 0.5 * size, x + 0.5 * size, y + 0.5 * size) for x, y in points]

    def overlap(a, b) -> float:
        dx = min(a[2], b[2]) - max(a[0], b[0])
        dy = min(a[3], b[3]) - max(a[1], b[1])
        return dx * dy if dx > 0 and dy > 0 else 0.0

    out = []
    gap = 0.55 * size
    for (x, y), text in zip(points, texts, strict=True):
        w, h = width(text), size
        spots = [
            (x + gap, y - gap), (x + gap, y + gap + h), (x - gap - w, y - gap), (x - gap - w, y + gap + h),
            (x - w / 2, y - gap - 0.2 * size), (x - w / 2, y + gap + h), (x + gap * 1.4, y + h / 3),
            (x - gap * 1.4 - w, y + h / 3),
        ]  # fmt: skip
        best, best_cost = spots[0], math.inf
        for sx, sy in spots:
            box = (sx, sy - above, sx + w, sy + below)
            cost = sum(overlap(box, b) for b in boxes) + sum(overlap(box, d) for d in dots)
            if cost < best_cost:
                best, best_cost = (sx, sy), cost
            if cost == 0:
                break
        boxes.append((best[0], best[1] - above, best[0] + w, best[1] + below))
        out.append(best)
    return out


def layout_id(bds: list[list[float]]) -> str:
    """A short stable name of a layout (its BD positions to the millimetre), so two pages can be seen to
    show the same layout."""
    text = json.dumps(np.round(np.asarray(bds, float), 3).tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def _compare_svg(index: int, data: dict[str, Any], side: float) -> str:
    """A small static map of one whole mission, for the side-by-side panel (a click selects it)."""
    pad = side * 0.03
    unit = side / 200.0
    y = lambda v: side - v  # noqa: E731
    pos = data["positions"]
    steps = max(len(pos) - 1, 1)
    d = " ".join(f"{'M' if i == 0 else 'L'}{x:.2f},{y(yy):.2f}" for i, (x, yy) in enumerate(pos))
    parts = [
        f'<figure class="compare-map" data-index="{index}"><svg viewBox="{-pad:.2f} {-pad:.2f} '
        f'{side + 2 * pad:.2f} {side + 2 * pad:.2f}" xmlns="http://www.w3.org/2000/svg">'
        f'<rect class="area" x="0" y="0" width="{side:.2f}" height="{side:.2f}"/>'
        f'<path class="path-done" d="{d}"/>'
    ]
    for (bx, by), r in zip(data["bds"], data["read_step"], strict=True):
        if r > 0:
            fill = _colour((r - 1) / max(steps - 1, 1))
            parts.append(
                f'<circle class="compare-bd" cx="{bx:.2f}" cy="{y(by):.2f}" r="{2.6 * unit:.2f}" fill="{fill}"/>'
            )
        else:
            parts.append(
                f'<circle class="compare-bd unread" cx="{bx:.2f}" cy="{y(by):.2f}" r="{3 * unit:.2f}"/>'
            )
    for s in data["hover_steps"]:
        hx, hy = pos[s]
        parts.append(f'<circle class="compare-hover" cx="{hx:.2f}" cy="{y(hy):.2f}" r="{2.4 * unit:.2f}"/>')
    tot = _totals(data)
    read = sum(r > 0 for r in data["read_step"])
    status = "all read" if data["all_read"] else f"INCOMPLETE: {read} of {len(data['read_step'])} read"
    caption = f"{data['method']}: {tot['mission']:.2f} s, {status}, {tot['hover_points']} hover points"
    parts.append(f"</svg><figcaption>{html.escape(caption)}</figcaption></figure>")
    return "".join(parts)


def script_json(data: Any) -> str:
    """``data`` as JSON safe inside a ``<script>`` element: no ``<``, ``>``, ``&`` or U+2028/9 left raw
    (so neither ``</script>`` nor ``<!--`` can end or bend the element), and never NaN or Infinity."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    for raw, escaped in (
        ("<", "\\u003c"),
        (">", "\\u003e"),
        ("&", "\\u0026"),
        ("\u2028", "\\u2028"),
        ("\u2029", "\\u2029"),
    ):
        text = text.replace(raw, escaped)
    return text


def script_hash(source: str) -> str:
    """The CSP source ``'sha256-...'`` that allows exactly the inline script ``source``."""
    return "'sha256-" + base64.b64encode(hashlib.sha256(source.encode("utf-8")).digest()).decode() + "'"


def render_html(
    missions: list[Mission], title: str = "mauav mission viewer", notes: list[str] | tuple[str, ...] = ()
) -> str:
    """The whole page for ``missions`` (one or more methods, ideally on one layout).

    ``notes`` are shown above the map (e.g. the jobs a partial reproduction lacks).
    """
    if not missions:
        raise ValueError("no mission to show")
    datas = [mission_data(m) for m in missions]
    side = max(m.side_m for m in missions)
    pad = side * 0.07
    unit = side / 200.0
    methods_svg = "".join(_svg_method(i, d, side) for i, d in enumerate(datas))
    layouts = {layout_id(d["bds"]) for d in datas}
    first = datas[0]
    where = (
        f"layout {layout_id(first['bds'])}, K = {len(first['bds'])} BDs, L = {side:g} m"
        if len(layouts) == 1
        else f"{len(layouts)} different layouts, L up to {side:g} m"
    )
    if len(layouts) > 1:
        notes = [*notes, f"these {len(datas)} missions are on {len(layouts)} different layouts: "
                 "side by side they compare different problems"]  # fmt: skip
    if any(d["nominal_bds"] is not None for d in datas):
        notes = [*notes, "a Monte Carlo draw: the grey squares are the BDs' nominal positions (what the "
                 "UAV knew), joined to their true ones; red dashes are reads that were expected and failed"]  # fmt: skip
    compare = "".join(_compare_svg(i, d, side) for i, d in enumerate(datas))
    rows = []
    for i, d in enumerate(datas):
        tot = _totals(d)
        status = (
            "yes" if d["all_read"] else f"no ({sum(r > 0 for r in d['read_step'])}/{len(d['read_step'])})"
        )
        rows.append(
            f'<tr data-index="{i}"><td>{html.escape(d["method"])}</td><td>{status}</td>'
            f"<td>{tot['mission']:.2f}</td><td>{tot['flying']:.2f}</td><td>{tot['turning']:.2f}</td>"
            f"<td>{tot['reading']:.3f}</td><td>{tot['energy']:.0f}</td><td>{tot['distance']:.1f}</td>"
            f"<td>{tot['hover_points']}</td></tr>"
        )
    buttons = "".join(
        f'<button class="method-button" data-index="{i}">{html.escape(d["method"])}</button>'
        for i, d in enumerate(datas)
    )
    stops = ", ".join(_VIRIDIS)
    payload = script_json({"side": side, "methods": datas, "energy_parts": list(ENERGY_NAMES)})
    css = _CSS.replace("UNIT", f"{unit:.4f}")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; style-src 'unsafe-inline'; script-src {script_hash(_JS)}; img-src data:">
<title>{html.escape(title)}</title><style>{css}</style></head>
<body>
<h1>{html.escape(title)} <span id="layout-line">{html.escape(where)}</span></h1>
{"".join(f'<p class="warning">{html.escape(n)}</p>' for n in notes)}
<div id="methods">{buttons}</div>
<div id="main">
<div id="map-box">
<svg id="map" viewBox="{-pad:.2f} {-pad:.2f} {side + 2 * pad:.2f} {side + 2 * pad:.2f}" xmlns="http://www.w3.org/2000/svg">
<defs>
<marker id="arrow-turn" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="5" markerHeight="5" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#d62728"/></marker>
<marker id="arrow-pointing" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="5" markerHeight="5" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#555"/></marker>
</defs>
<rect class="area" x="0" y="0" width="{side:.2f}" height="{side:.2f}"/>
{_ticks_svg(side, pad, unit)}
<circle id="readable" cx="-1000" cy="-1000" r="0"/>
{methods_svg}
<circle id="uav" cx="{datas[0]["positions"][0][0]:.2f}" cy="{side - datas[0]["positions"][0][1]:.2f}" r="{3.6 * unit:.2f}"><title>UAV</title></circle>
</svg>
<div id="colorbar-box"><span id="cb-low">step 1</span><div id="colorbar" style="background: linear-gradient(to right, {stops})"></div><span id="cb-high">step</span>
<span class="legend"><span class="swatch unread-swatch"></span> never read <span class="swatch hp-swatch"></span> hover point (step that read a BD) <span class="swatch turn-swatch"></span> MA turn order <span class="swatch point-swatch"></span> initial pointing</span></div>
<div id="controls"><button id="play">play</button>
<input id="step" type="range" min="0" max="0" value="0" step="1" aria-label="step">
<span id="step-label">step 0</span></div>
</div>
<div id="side">
<h2 id="method-title"></h2><p id="status"></p>
<h3>Mission time so far <span id="time-total"></span></h3><div id="time-bars"></div>
<h3>Energy so far <span id="energy-total"></span></h3><div id="energy-bars"></div>
<h3>This step</h3><p id="step-detail">the start: nothing flown yet</p>
</div></div>
<h2>Side by side</h2>
<div id="compare">{compare}</div>
<h2>All methods</h2>
<table id="totals"><thead><tr><th>method</th><th>all read</th><th>mission time [s]</th><th>flying [s]</th>
<th>turning [s]</th><th>reading [s]</th><th>energy [J]</th><th>distance [m]</th><th>hover points</th></tr></thead>
<tbody>{"".join(rows)}</tbody></table>
<p class="note">A hover point is a step that read at least one BD. Hover over a hover point, a BD or an arrow for its numbers;
click a hover point to show the antenna's readable region around it. Built by mauav, offline: this file loads nothing.</p>
<script type="application/json" id="mission-data">{payload}</script>
<script>{_JS}</script>
</body></html>
"""


_CSS = """
body { font: 14px system-ui, sans-serif; margin: 16px; color: #222; }
h1 { font-size: 18px; margin: 0 0 6px; } h2 { font-size: 16px; margin: 8px 0; } h3 { font-size: 14px; margin: 10px 0 4px; }
#main { display: flex; gap: 24px; align-items: flex-start; flex-wrap: wrap; }
#map-box { flex: 0 0 auto; width: max(300px, min(640px, 92vw, calc(100vh - 230px))); }
#map { width: 100%; height: auto; background: #fff; border: 1px solid #ccc; }
#side { flex: 1 1 300px; min-width: 280px; max-width: 520px; }
.area { fill: #fafafa; stroke: #999; stroke-width: calc(0.6px * UNIT); }
.axis { font-size: calc(6px * UNIT); fill: #666; }
.tick { stroke: #999; stroke-width: calc(0.5px * UNIT); } .tick-label { font-size: calc(5.5px * UNIT); fill: #666; }
#layout-line { font-weight: normal; color: #555; font-size: 14px; margin-left: 8px; }
#compare { display: flex; flex-wrap: wrap; gap: 12px; } .compare-map { margin: 0; width: 240px; cursor: pointer; }
.compare-map svg { width: 100%; height: auto; border: 1px solid #ccc; background: #fff; }
.compare-map.active svg { border: 2px solid #1f77b4; } .compare-map figcaption { font-size: 12px; }
.compare-hover { fill: #fff; stroke: #111; stroke-width: calc(0.6px * UNIT); }
.compare-bd { stroke: #222; stroke-width: calc(0.3px * UNIT); }
.compare-bd.unread { fill: none; stroke: #d62728; stroke-width: calc(1px * UNIT); }
.path { fill: none; stroke: #bbb; stroke-width: calc(0.9px * UNIT); }
.path-done { fill: none; stroke: #333; stroke-width: calc(1.3px * UNIT); }
.path-home { fill: none; stroke: #888; stroke-width: calc(0.9px * UNIT); stroke-dasharray: calc(3px * UNIT); }
.bd-reach { fill: none; stroke: #9467bd; stroke-width: calc(0.4px * UNIT); stroke-dasharray: calc(1.5px * UNIT); }
.bd { stroke: #222; stroke-width: calc(0.3px * UNIT); }
.bd.pending { fill-opacity: 0.18; stroke-opacity: 0.5; }
.bd.unread { fill: none; stroke: #d62728; stroke-width: calc(1px * UNIT); }
.bd-nominal { fill: none; stroke: #555; stroke-width: calc(0.4px * UNIT); }
.bd-error { stroke: #777; stroke-width: calc(0.3px * UNIT); }
.failed-read { stroke: #d62728; stroke-width: calc(0.5px * UNIT); stroke-dasharray: calc(1.2px * UNIT); }
.hover-point circle { fill: #fff; stroke: #111; stroke-width: calc(0.8px * UNIT); cursor: pointer; }
.hover-point text { font-size: calc(6px * UNIT); fill: #111; pointer-events: none; }
.hover-point.future { opacity: 0.25; }
.hover-point.selected circle { fill: #ffd54f; }
.turns { display: none; } .turns.on { display: inline; }
.turn { stroke: #d62728; stroke-width: calc(0.6px * UNIT); }
.turn-order { font-size: calc(5.5px * UNIT); fill: #d62728; font-weight: bold; }
.pointing { stroke: #555; stroke-width: calc(0.7px * UNIT); stroke-dasharray: calc(2px * UNIT) calc(1.5px * UNIT); }
#readable { fill: rgba(31, 119, 180, 0.08); stroke: #1f77b4; stroke-width: calc(0.5px * UNIT); stroke-dasharray: calc(2px * UNIT); }
#uav { fill: #ff7f0e; stroke: #222; stroke-width: calc(0.6px * UNIT); }
#colorbar-box { display: flex; align-items: center; gap: 6px; flex-wrap: wrap; margin: 6px 0; font-size: 12px; }
#colorbar { width: 180px; height: 12px; border: 1px solid #999; }
.legend { margin-left: 8px; } .swatch { display: inline-block; width: 10px; height: 10px; margin: 0 2px 0 8px; vertical-align: middle; }
.unread-swatch { border: 2px solid #d62728; border-radius: 50%; width: 7px; height: 7px; }
.hp-swatch { border: 1px solid #111; border-radius: 50%; background: #fff; }
.turn-swatch { background: #d62728; height: 2px; } .point-swatch { border-top: 2px dashed #555; height: 0; }
#controls { display: flex; gap: 8px; align-items: center; } #step { flex: 1; }
.bar-row { display: flex; align-items: center; gap: 6px; margin: 2px 0; font-size: 13px; }
.bar-label { width: 110px; } .bar { height: 12px; background: #1f77b4; min-width: 1px; }
.bar-value { white-space: nowrap; }
.method-button { margin: 0 4px 6px 0; } .method-button.active { background: #1f77b4; color: #fff; }
table { border-collapse: collapse; font-size: 13px; } td, th { border: 1px solid #ccc; padding: 3px 6px; text-align: right; }
td:first-child, th:first-child { text-align: left; } tbody tr { cursor: pointer; } tbody tr.active { background: #e3f0fb; }
.note { color: #666; font-size: 12px; max-width: 900px; }
.warning { color: #a40000; font-weight: 600; max-width: 900px; }
"""

_JS = r"""
(function () {
  "use strict";
  const DATA = JSON.parse(document.getElementById("mission-data").textContent);
  const SIDE = DATA.side;
  const slider = document.getElementById("step");
  const label = document.getElementById("step-label");
  const uav = document.getElementById("uav");
  const readable = document.getElementById("readable");
  const playButton = document.getElementById("play");
  const TIME = [["fly_time_s", "flying"], ["ma_time_s", "turning"], ["read_time_s", "reading"]];
  const ENERGY = DATA.energy_parts;
  let current = 0, step = 0, selected = null, timer = null;

  function group(i) { return document.querySelector('g.method[data-index="' + i + '"]'); }
  function fmt(x, d) { return Number(x).toFixed(d); }

  function bars(box, names, values, total, unit, digits) {
    box.innerHTML = "";
    names.forEach(function (name, i) {
      const row = document.createElement("div");
      row.className = "bar-row";
      const width = total > 0 ? Math.max(0.5, 100 * values[i] / total) : 0;
      row.innerHTML = '<span class="bar-label">' + name + '</span><span class="bar" style="width:' +
        (2.2 * width) + 'px"></span><span class="bar-value">' + fmt(values[i], digits[i]) + " " + unit + "</span>";
      box.appendChild(row);
    });
  }

  function select(hoverStep) {
    const m = DATA.methods[current], g = group(current);
    g.querySelectorAll(".turns.on, .hover-point.selected").forEach(function (el) {
      el.classList.remove("on"); el.classList.remove("selected");
    });
    selected = hoverStep;
    if (hoverStep === null || m.radius_m === null) { readable.setAttribute("r", 0); }
    if (hoverStep === null) return;
    const p = m.positions[hoverStep];
    readable.setAttribute("cx", p[0]); readable.setAttribute("cy", SIDE - p[1]);
    readable.setAttribute("r", m.radius_m === null ? 0 : m.radius_m);
    const turns = g.querySelector('.turns[data-step="' + hoverStep + '"]');
    if (turns) turns.classList.add("on");
    const hp = g.querySelector('.hover-point[data-step="' + hoverStep + '"]');
    if (hp) hp.classList.add("selected");
  }

  function setStep(s) {
    const m = DATA.methods[current], g = group(current);
    const last = m.positions.length - 1;
    step = Math.max(0, Math.min(last, s | 0));
    slider.value = step;
    label.textContent = "step " + step + " of " + last;
    const p = m.positions[step];
    uav.setAttribute("cx", p[0]); uav.setAttribute("cy", SIDE - p[1]);
    g.querySelector(".path-done").setAttribute("d", m.positions.slice(0, step + 1).map(function (q, i) {
      return (i ? "L" : "M") + q[0] + "," + (SIDE - q[1]);
    }).join(" "));
    g.querySelectorAll(".bd").forEach(function (el) {
      const r = Number(el.getAttribute("data-read-step"));
      el.classList.toggle("pending", r > step);
    });
    g.querySelectorAll(".hover-point").forEach(function (el) {
      el.classList.toggle("future", Number(el.getAttribute("data-step")) > step);
    });
    const times = TIME.map(function (t) { return m.time[t[0]].slice(0, step).reduce(function (a, b) { return a + b; }, 0); });
    const totalTime = TIME.map(function (t) { return m.time[t[0]].reduce(function (a, b) { return a + b; }, 0); })
      .reduce(function (a, b) { return a + b; }, 0);
    const energy = [0, 0, 0, 0];
    m.energy.slice(0, step).forEach(function (e) { for (let i = 0; i < 4; i++) energy[i] += e[i]; });
    const totalEnergy = m.energy.reduce(function (a, e) { return a + e[0] + e[1] + e[2] + e[3]; }, 0);
    const sumTime = times.reduce(function (a, b) { return a + b; }, 0);
    document.getElementById("time-total").textContent = fmt(sumTime, 2) + " of " + fmt(totalTime, 2) + " s";
    document.getElementById("energy-total").textContent =
      fmt(energy.reduce(function (a, b) { return a + b; }, 0), 1) + " of " + fmt(totalEnergy, 1) + " J";
    bars(document.getElementById("time-bars"), TIME.map(function (t) { return t[1]; }), times, totalTime, "s", [2, 3, 4]);
    bars(document.getElementById("energy-bars"), ENERGY, energy, totalEnergy, "J", [1, 1, 3, 2]);
    const detail = document.getElementById("step-detail");
    if (step === 0) {
      detail.textContent = "the start: nothing flown yet";
    } else {
      const e = m.energy[step - 1], read = m.served[step - 1];
      detail.textContent = "flew " + fmt(m.distance[step - 1], 1) + " m in " + fmt(m.time.fly_time_s[step - 1], 2) +
        " s; turned " + fmt(m.time.ma_time_s[step - 1], 3) + " s; read " + read.length + " BD(s)" +
        (read.length ? " (" + read.join(", ") + ")" : "") + " in " + fmt(m.time.read_time_s[step - 1], 4) +
        " s; energy " + fmt(e[0] + e[1] + e[2] + e[3], 1) + " J";
    }
    const hovered = m.hover_steps.filter(function (h) { return h <= step; });
    select(hovered.length ? hovered[hovered.length - 1] : null);
  }

  function showMethod(i) {
    stop();
    current = Math.max(0, Math.min(DATA.methods.length - 1, i | 0));
    const m = DATA.methods[current];
    document.querySelectorAll("g.method").forEach(function (g) {
      g.style.display = Number(g.getAttribute("data-index")) === current ? "" : "none";
    });
    document.querySelectorAll(".method-button, #totals tbody tr, .compare-map").forEach(function (el) {
      el.classList.toggle("active", Number(el.getAttribute("data-index")) === current);
    });
    document.getElementById("method-title").textContent = m.method + " (" + m.antenna_label + ")";
    const readCount = m.read_step.filter(function (r) { return r > 0; }).length;
    document.getElementById("status").textContent = m.all_read ? "all " + m.read_step.length + " BDs read" :
      "did not finish: " + readCount + " of " + m.read_step.length + " BDs read";
    const last = m.positions.length - 1;
    slider.max = last;
    document.getElementById("cb-high").textContent = "step " + Math.max(last, 1);
    setStep(last);
  }

  function stop() { if (timer !== null) { clearInterval(timer); timer = null; playButton.textContent = "play"; } }
  function play() {
    if (timer !== null) { stop(); return; }
    const last = DATA.methods[current].positions.length - 1;
    if (step >= last) setStep(0);
    playButton.textContent = "pause";
    timer = setInterval(function () {
      if (step >= DATA.methods[current].positions.length - 1) { stop(); return; }
      setStep(step + 1);
    }, 500);
  }

  slider.addEventListener("input", function () { stop(); setStep(Number(slider.value)); });
  playButton.addEventListener("click", play);
  document.querySelectorAll(".method-button, #totals tbody tr, .compare-map").forEach(function (el) {
    el.addEventListener("click", function () { showMethod(Number(el.getAttribute("data-index"))); });
  });
  document.querySelectorAll(".hover-point").forEach(function (el) {
    el.addEventListener("click", function () { select(Number(el.getAttribute("data-step"))); });
  });
  const hash = new URLSearchParams(location.hash.slice(1));
  showMethod(Number(hash.get("method") || 0));
  if (hash.has("step")) setStep(Number(hash.get("step")));
  window.mauavViewer = { setStep: setStep, showMethod: showMethod, play: play };
})();
"""
