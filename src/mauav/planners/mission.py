"""The mission time of a visit sequence, and a local search on the visit points that lowers it.

A plan is an order of the BDs with one visit point each. Flown in order, a
visit whose BD an earlier hover point already read is skipped; every other
visit is a hover point, where every unread BD that meets C4 and C5 is read
(as in the environment, docs/environment.md). Its mission time is eq. (15):

    T = distance / v_u + sum over hover points of (T_MA + T_BC),

the distance including the flight home with ``scenario.return_to_start``,

T_MA the least turning time over the initial pointings (the configured
serving order, ``physics.turn_order``), T_BC = sum S_k / R_k. The shortest
tour is not always the quickest mission: a hover point that reads several
BDs turns between them. :meth:`MissionModel.refine` moves one hover point at
a time (along the chord between its neighbours, towards its BD, around its
BD's disc) while its BD stays readable, keeping a move when the mission time
falls.
"""

import time
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.physics.antennas import AntennaModel, get_antenna
from mauav.physics.start_pointing import start_turn_times
from mauav.planners.readability import link_matrix


@partial(jax.jit, static_argnames="antenna")
def _turning(
    points: jax.Array, masks: jax.Array, bd: jax.Array, config: Config, antenna: AntennaModel
) -> jax.Array:
    """[H] least turning time [s] of serving ``masks`` [H, K] from ``points`` [H, 2]."""

    def one(xy, mask):
        t = start_turn_times(xy, mask, bd, config, antenna)[2]
        return jnp.where(jnp.sum(mask) > 1, jnp.min(t), 0.0)

    return jax.vmap(one)(points, masks)


TURN_BATCH = 32
"""Hover points per turning-time call (a power of two: a few compiled shapes)."""


class MissionModel:
    """Mission time of visit sequences on one layout, with one antenna (see the module docstring)."""

    def __init__(
        self,
        config: Config,
        bd_xy: np.ndarray,
        data_bits: np.ndarray,
        start: np.ndarray,
        antenna: str | AntennaModel,
        xi_db: np.ndarray | None = None,
    ) -> None:
        self.config = config
        self.xi_db = None if xi_db is None else np.asarray(xi_db, np.float64)
        self.closed = bool(config.scenario.return_to_start)
        self.bd = np.asarray(bd_xy, np.float64)
        self.bits = np.asarray(data_bits, np.float64)
        self.start = np.asarray(start, np.float64)
        self.k = len(self.bd)
        self.speed = float(config.scenario.speed_m_s)
        self.side = float(config.scenario.side_m)
        self.antenna = get_antenna(antenna)
        self.turns = self.antenna.steerable
        self._bd32 = jnp.asarray(self.bd, jnp.float32)
        self._turn_cache: dict[tuple[bytes, bytes], float] = {}

    def links(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """[P, K] readable and [P, K] read time S_k / R_k [s] (inf where unreadable)."""
        ok, rate = link_matrix(points, self.bd, self.config, self.antenna, self.xi_db)
        return ok, np.where(ok, self.bits[None] / np.maximum(rate, 1e-30), np.inf)

    def _turning(self, points: np.ndarray, masks: np.ndarray) -> np.ndarray:
        if not self.turns:
            return np.zeros(len(points))
        out = np.zeros(len(points))
        todo = []
        for i, (p, m) in enumerate(zip(points, masks, strict=True)):
            if m.sum() <= 1:
                continue
            key = (np.asarray(p, np.float32).tobytes(), m.tobytes())
            if key in self._turn_cache:
                out[i] = self._turn_cache[key]
            else:
                todo.append((i, key))
        # at most TURN_BATCH points per call: each costs K x K turning states (memory bounded in K)
        for lo in range(0, len(todo), TURN_BATCH):
            part = todo[lo : lo + TURN_BATCH]
            idx = [i for i, _ in part]
            size = max(8, 1 << (len(idx) - 1).bit_length())
            pts = np.zeros((size, 2), np.float32)
            msk = np.zeros((size, self.k), bool)
            pts[: len(idx)] = points[idx]
            msk[: len(idx)] = masks[idx]
            t = np.asarray(
                _turning(jnp.asarray(pts), jnp.asarray(msk), self._bd32, self.config, self.antenna)
            )[: len(idx)]
            for (i, key), v in zip(part, t, strict=True):
                self._turn_cache[key] = float(v)
                out[i] = float(v)
        return out

    def walk(self, order: np.ndarray, visits: np.ndarray, readable: np.ndarray):
        """(kept visit positions, masks [H, K] of BDs read at each): skip visits already read."""
        read = np.zeros(self.k, bool)
        kept, masks = [], []
        for i, k in enumerate(order):
            if read[k]:
                continue
            mask = readable[i] & ~read
            mask[k] = True  # the visit is placed to read its BD; the caller checks readability
            kept.append(i)
            masks.append(mask)
            read |= mask
        return np.asarray(kept, int), np.asarray(masks).reshape(-1, self.k)

    def mission_time(self, order: np.ndarray, visits: np.ndarray, links=None) -> float:
        """Mission time [s] of flying ``visits`` [K, 2] (visit i reads BD order[i])."""
        readable, read_time = self.links(visits) if links is None else links
        kept, masks = self.walk(order, visits, readable)
        pts = visits[kept]
        path = np.vstack([self.start[None], pts, self.start[None] if self.closed else np.zeros((0, 2))])
        fly = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) / self.speed
        reading = float(np.sum(np.where(masks, read_time[kept], 0.0)))
        return fly + reading + float(np.sum(self._turning(pts, masks)))

    def refine(
        self,
        order: np.ndarray,
        visits: np.ndarray,
        radius: float | np.ndarray,
        deadline: float,
        max_passes: int | None = None,
    ) -> np.ndarray:
        """Move hover points one at a time while the mission time falls (visits [K, 2] -> improved).

        ``radius``: the BDs' readable radius [m], one or one per BD [K]. The search stops at
        ``deadline`` (``time.perf_counter()``) or after ``max_passes`` passes over the hover points.
        """
        radii = np.broadcast_to(np.asarray(radius, np.float64), (self.k,))
        visits = np.asarray(visits, np.float64).copy()
        links = self.links(visits)
        best = self.mission_time(order, visits, links)
        improved, passes = True, 0
        while improved and time.perf_counter() < deadline and (max_passes is None or passes < max_passes):
            improved, passes = False, passes + 1
            kept, _ = self.walk(order, visits, links[0])
            for n, i in enumerate(kept):
                if time.perf_counter() >= deadline:
                    break
                own = self.bd[order[i]]
                prev = self.start if n == 0 else visits[kept[n - 1]]
                nxt = visits[kept[n + 1]] if n + 1 < len(kept) else (self.start if self.closed else None)
                cands = _candidates(visits[i], own, prev, nxt, float(radii[order[i]]), self.side)
                if not len(cands):
                    continue
                c_ok, c_time = self.links(cands)
                for c, ok_row, t_row in zip(cands, c_ok, c_time, strict=True):
                    if not ok_row[order[i]]:
                        continue
                    trial = visits.copy()
                    trial[i] = c
                    trial_links = (links[0].copy(), links[1].copy())
                    trial_links[0][i], trial_links[1][i] = ok_row, t_row
                    value = self.mission_time(order, trial, trial_links)
                    if value < best - 1e-6:
                        best, visits, links, improved = value, trial, trial_links, True
        return visits


def _candidates(
    q: np.ndarray, own: np.ndarray, prev: np.ndarray, nxt, radius: float, side: float
) -> np.ndarray:
    """Trial positions for one hover point, all within ``radius`` of its BD and inside the area
    [0, ``side``]^2 (a point turned about a BD near the edge can leave it, and no plan may fly there)."""
    out = [q + f * (own - q) for f in (0.15, 0.4, 1.0)]
    offset = q - own
    ang = np.arctan2(offset[1], offset[0])
    rad = min(float(np.linalg.norm(offset)), radius)
    for d in (-0.3, -0.1, 0.1, 0.3):
        out.append(own + rad * np.array([np.cos(ang + d), np.sin(ang + d)]))
    if nxt is not None:
        seg = nxt - prev
        ts = np.linspace(0.0, 1.0, 25)
        pts = prev[None] + ts[:, None] * seg[None]
        inside = pts[np.linalg.norm(pts - own, axis=1) <= radius]
        if len(inside):
            out += list(inside[np.linspace(0, len(inside) - 1, min(5, len(inside))).astype(int)])
    pts = np.asarray(out)
    inside_area = np.all((pts >= 0.0) & (pts <= side), axis=1)
    return pts[(np.linalg.norm(pts - own, axis=1) <= radius) & inside_area]
