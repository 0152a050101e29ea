"""Figures drawn from saved data only (never trains)."""

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mauav.fileio import write_bytes_atomic


def save_figure(fig: Any, path_stem: Path, note: str | None = None) -> list[Path]:
    """Write ``fig`` as PNG and PDF next to each other, atomically; return the paths.

    ``note`` (e.g. the jobs a partial sweep lacks) is printed in red under the figure.
    """
    import io
    import textwrap

    if note:
        fig.text(0.5, -0.02, textwrap.fill(note, 150), ha="center", va="top", fontsize=7, color="#a40000")

    paths = []
    for ext in ("png", "pdf"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=150, bbox_inches="tight")
        path = path_stem.with_suffix(f".{ext}")
        write_bytes_atomic(path, buf.getvalue())
        paths.append(path)
    plt.close(fig)
    return paths


def plot_trajectories(
    trajectories: dict[str, dict], side_m: float, path_stem: Path, note: str | None = None
) -> list[Path]:
    """One panel per method: the path, hover points, and BDs coloured by the step that read them.

    ``trajectories`` maps a method name to a ``Trajectory.to_dict()`` plus an optional ``"label"``.
    A hover point is a step that read at least one BD. A method that did not
    read every BD says so in its panel title.
    """
    names = list(trajectories)
    cols = min(3, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.2 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):
        t = trajectories[name]
        pos = np.asarray(t["positions_m"])
        bd = np.asarray(t["bd_xy_m"])
        read_at = np.asarray(t["read_at_step"])
        steps = max(len(pos) - 1, 1)
        cmap = plt.get_cmap("viridis")
        norm = matplotlib.colors.Normalize(1, max(steps, 2))
        colours = [cmap(norm(r + 1)) if r >= 0 else (0.8, 0.1, 0.1, 1.0) for r in read_at]
        ax.plot(pos[:, 0], pos[:, 1], "-", color="0.4", lw=1.2, zorder=1)
        end = np.asarray(t.get("end_xy_m", pos[-1]), float)
        if np.linalg.norm(end - pos[-1]) > 1e-6:  # the flight home (scenario.return_to_start)
            ax.plot([pos[-1, 0], end[0]], [pos[-1, 1], end[1]], "--", color="0.5", lw=1.0, zorder=1)
        served = np.asarray(t["served"]).any(axis=1) if len(t["served"]) else np.zeros(0, bool)
        hp = pos[1:][served] if len(served) else pos[:0]
        ax.scatter(hp[:, 0], hp[:, 1], marker="x", s=40, color="k", zorder=3, label="hover point")
        ax.scatter(bd[:, 0], bd[:, 1], c=colours, s=22, zorder=2, label="BD (colour: step that read it)")
        unread = read_at < 0
        if unread.any():
            ax.scatter(
                bd[unread, 0],
                bd[unread, 1],
                facecolors="none",
                edgecolors="r",
                s=60,
                zorder=4,
                label="never read",
            )
        ax.plot(pos[0, 0], pos[0, 1], "s", color="tab:orange", zorder=4, label="start")
        ax.set_xlim(-5, side_m + 5)
        ax.set_ylim(-5, side_m + 5)
        ax.set_aspect("equal")
        title = t.get("label", name)
        if (read_at < 0).any() and "not finish" not in title and "only" not in title:
            title += f" (did not finish: {int((read_at >= 0).sum())}/{len(read_at)} read)"
        ax.set_title(title, fontsize=9)
        bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm, cmap), ax=ax, fraction=0.046, pad=0.02)
        bar.set_label("step that read the BD", fontsize=7)
        bar.ax.tick_params(labelsize=7)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    for ax in list(axes.flat)[len(names) :]:
        ax.axis("off")
    legend: dict[str, Any] = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    handles, labels = list(legend.values()), list(legend)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    return save_figure(fig, path_stem, note)


def plot_generalist_curves(
    curves: dict[str, list[dict]], path_stem: Path, fine_tuned_from: dict[str, float] | None = None
) -> list[Path]:
    """Generalist training curves (``metrics.csv`` rows of ``mauav train-generalist``), one panel per antenna:
    the greedy mission time on the validation layouts and the training batches' mean, against hours of
    training. ``fine_tuned_from``: per antenna, the hour a fine-tuning run took over (a dashed line)."""
    fig, axes = plt.subplots(1, len(curves), figsize=(5.2 * len(curves), 3.6), squeeze=False)
    for ax, (name, rows) in zip(axes[0], curves.items(), strict=True):
        hours = np.array([r["wall_s"] for r in rows]) / 3600.0
        ax.plot(
            hours, [r["val_greedy_mission_s"] for r in rows], label="validation, greedy (K = 20, L = 200 m)"
        )
        ax.plot(
            hours,
            [r["train_mission_s"] for r in rows],
            alpha=0.6,
            label="training batches, sampled (K 10-50, L 100-300 m)",
        )
        if fine_tuned_from and name in fine_tuned_from:
            ax.axvline(
                fine_tuned_from[name], color="0.4", linestyle="--", linewidth=1, label="fine-tuning from here"
            )
        steps = rows[-1]["iteration"] if rows else 0
        ax.set_title(f"{name}: {steps} gradient steps")
        ax.set_xlabel("training time [h] (one core)")
        ax.set_ylabel("mean mission time [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path_stem)


def plot_close_enough_tour(
    centres: np.ndarray,
    radii: np.ndarray,
    depot: np.ndarray,
    visits: np.ndarray,
    closed: bool,
    title: str,
    path: Path,
) -> Path:
    """Draw a close-enough tour (every disc, the depot, the visits in tour order joined by the path) and
    write it to ``path``, PNG or SVG by its suffix, atomically."""
    import io

    fmt = path.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise ValueError(f"--plot {str(path)!r}: give a .png or .svg file")
    fig, ax = plt.subplots(figsize=(6, 6))
    for (x, y), r in zip(np.asarray(centres), np.asarray(radii), strict=True):
        ax.add_patch(plt.Circle((x, y), r, fill=True, alpha=0.15, color="tab:blue", lw=0.5))
    route = np.vstack([depot[None], visits, depot[None]] if closed else [depot[None], visits])
    ax.plot(route[:, 0], route[:, 1], "-", color="tab:red", lw=1.2)
    ax.plot(visits[:, 0], visits[:, 1], "o", color="tab:red", ms=2.5)
    ax.plot(*depot, "k*", ms=10, label="depot")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=150, bbox_inches="tight")
    plt.close(fig)
    write_bytes_atomic(path, buf.getvalue())
    return path
