"""Plan many layouts with one registered method: one row per layout (JSON Lines), and a summary.

A batched method (the generalist policy) plans every layout of one K in one
call on the device; a search (the planners) plans its layouts one per core,
in a pool of single-threaded processes. Rows are appended to ``OUT.partial``
as they come, so an interrupted batch resumes where it stopped (the layouts
already in it are not planned again), and the file is renamed to ``OUT``
when every layout is done.
"""

import json
import multiprocessing
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from mauav.config import Config
from mauav.fileio import write_json_atomic
from mauav.planning import get_method
from mauav.runs.jobs import SINGLE_THREAD_XLA_FLAGS

LayoutSource = tuple[str, Any]
"""A layout's name in the rows (``"seed:7"`` or a file's path) and where it comes from (a seed or a path)."""


def _layout(config: Config, source: Any):
    from mauav.env.layout import layout_from_seed, load_layout

    if isinstance(source, int):
        return layout_from_seed(source, config.scenario)
    return load_layout(source, config.scenario)


def plan_row(name: str, plan) -> dict[str, Any]:
    """The row of one planned layout."""
    s = plan.summary
    return {
        "layout": name,
        "mission_time_s": s.mission_time_s,
        "all_read": s.all_read,
        "bds_read": s.bds_read,
        "num_bds": s.num_bds,
        "hover_points": s.hover_points,
        "distance_m": s.distance_m,
        "planning_time_s": plan.planning_time_s,
        "method": plan.label,
    }


def _plan_chunk(args: tuple) -> list[dict[str, Any]]:
    config_dict, antenna, method_name, options, chunk = args
    config = Config.from_dict(config_dict)
    method = get_method(method_name)
    layouts = [_layout(config, source) for _, source in chunk]
    rows: list[dict[str, Any] | None] = [None] * len(chunk)
    for k in sorted({layout.num_bds for layout in layouts}):  # one batch per K
        index = [i for i, layout in enumerate(layouts) if layout.num_bds == k]
        sized = config if k == config.scenario.num_bds else config.with_overrides({"scenario.num_bds": k})
        plans = method.planner.plan_batch(sized, [layouts[i] for i in index], antenna, options)
        for i, plan in zip(index, plans, strict=True):
            rows[i] = plan_row(chunk[i][0], plan)
    return rows


def _worker_init() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's: it stops the pool


def _read_rows(path: Path) -> list[dict[str, Any]]:
    rows = []
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                break  # a row cut short by an interruption: planned again
    return rows


def plan_batch_rows(
    config: Config,
    sources: list[LayoutSource],
    antenna: str,
    method_name: str,
    options: Any,
    out: Path,
    workers: int = 1,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Plan every layout of ``sources`` into ``out`` (JSON Lines), resuming ``out.partial``; the rows."""
    method = get_method(method_name)
    partial = out.with_name(out.name + ".partial")
    done = {row["layout"]: row for row in _read_rows(partial)}
    todo = [s for s in sources if s[0] not in done]
    with partial.open("w") as handle:  # rewritten whole: a cut row is dropped
        for row in done.values():
            handle.write(json.dumps(row) + "\n")
        for row in _rows(config, todo, antenna, method, options, workers):
            done[row["layout"]] = row
            handle.write(json.dumps(row) + "\n")
            handle.flush()
            if on_row:
                on_row(row)
    rows = [done[name] for name, _ in sources]
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text("".join(json.dumps(row) + "\n" for row in rows))
    os.replace(tmp, out)
    partial.unlink(missing_ok=True)
    return rows


def _rows(config, todo, antenna, method, options, workers) -> Iterator[dict[str, Any]]:
    if not todo:
        return
    if method.batched or workers <= 1:
        # a batched method plans one K at a time in one call; a search, one layout after another here
        size = len(todo) if method.batched else 1
        for i in range(0, len(todo), size):
            yield from _plan_chunk((config.to_dict(), antenna, method.name, options, todo[i : i + size]))
        return
    os.environ.setdefault("XLA_FLAGS", SINGLE_THREAD_XLA_FLAGS)  # the spawned workers inherit it
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(workers, initializer=_worker_init) as pool:
        tasks = [(config.to_dict(), antenna, method.name, options, [s]) for s in todo]
        for rows in pool.imap(_plan_chunk, tasks):  # in order: the same file whatever the timing
            yield from rows


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per batch: layouts, how many read every BD, the mission time of those (mean, worst), planning time."""
    complete = [r for r in rows if r["all_read"]]
    times = np.array([r["mission_time_s"] for r in complete])
    planning = np.array([r["planning_time_s"] for r in rows])
    return {
        "layouts": len(rows),
        "all_read": len(complete),
        "mission_time_s_mean": float(times.mean()) if len(times) else None,
        "mission_time_s_max": float(times.max()) if len(times) else None,
        "planning_time_s_total": float(planning.sum()),
        "method": rows[0]["method"] if rows else None,
    }


def write_summary(path: Path, summary: dict[str, Any], extra: dict[str, Any]) -> None:
    write_json_atomic(path, summary | extra)


__all__ = ["plan_batch_rows", "plan_row", "summarise", "write_summary"]
