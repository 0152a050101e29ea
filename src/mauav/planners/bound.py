"""A provable lower bound on the mission time of a layout (derivation in docs/planner.md).

mission time = T_fly + T_MA + T_BC >= LB_fly + LB_MA + LB_BC, with

- **reading**: every BD is read once at a rate of at most R_max, the rate
  straight below the UAV (the largest over all horizontal distances, as the
  path loss grows with distance under the default LoS model; the bound takes
  the largest rate over a fine grid of distances to stay valid otherwise):
  LB_BC = sum_k S_k / R_max;
- **flying**: BD k can only be read from within r_max of it (r_max: the
  largest horizontal distance at which C4 and C5 hold anywhere). Let q_k be
  the point from which the UAV first reads BD k, visited in some order. The
  path passes through the q_k in that order, and |q_i - q_j| >= |p_i - p_j| -
  2 r_max, |q_k - s| >= |p_k - s| - r_max. So the flown distance is at least
  the weight of a Hamiltonian path on the complete graph over {s} and the BDs
  with weights max(0, |p_i - p_j| - 2 r_max) (and max(0, |p_k - s| - r_max)
  from the start), which is at least that graph's minimum spanning tree:
  LB_fly = MST / v_u. Two more valid bounds, often stronger for the MA's
  large radius: the farthest BD must be approached to within r_max
  (|p_k - s| - r_max), and for any two BDs the path reaches one disk and then
  the other (min(|p_i - s|, |p_j - s|) + |p_i - p_j| - 3 r_max); the bound is
  the largest of the three;
- **turning**: LB_MA = 0 (the MA's first pointing at each hover point is
  free, and BDs may share a direction).
"""

import dataclasses

import jax.numpy as jnp
import numpy as np

from mauav.config import Config
from mauav.env import Layout
from mauav.physics.backscatter import data_rate_bps, meets_sensitivity
from mauav.physics.channel import mean_path_loss_db
from mauav.physics.geometry import distance_3d_m, elevation_rad
from mauav.physics.link import antenna_gain_dbi, coverage_radius_m


@dataclasses.dataclass(frozen=True)
class LowerBound:
    """Parts of the lower bound [s] and the flight-distance bound [m]."""

    fly_time_s: float
    read_time_s: float
    ma_time_s: float
    distance_m: float
    read_radius_m: float
    max_rate_bps: float

    @property
    def mission_time_s(self) -> float:
        return self.fly_time_s + self.read_time_s + self.ma_time_s

    def gap(self, mission_time_s: float) -> float:
        """(plan - bound) / bound."""
        return (mission_time_s - self.mission_time_s) / self.mission_time_s


def _mst_weight(weights: np.ndarray) -> float:
    """Prim's algorithm on a dense symmetric weight matrix."""
    n = weights.shape[0]
    in_tree = np.zeros(n, bool)
    in_tree[0] = True
    best = weights[0].copy()
    total = 0.0
    for _ in range(n - 1):
        cand = np.where(in_tree, np.inf, best)
        j = int(np.argmin(cand))
        total += float(cand[j])
        in_tree[j] = True
        best = np.minimum(best, weights[j])
    return total


def _max_rate_and_radius(config: Config, antenna: str) -> tuple[float, float]:
    gain = antenna_gain_dbi(config, antenna)
    h = config.scenario.altitude_m
    d = jnp.linspace(0.0, 2.0 * float(config.scenario.side_m) + 100.0, 20001)
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain, config.radio)
    ok = np.asarray(meets_sensitivity(loss, config.radio))
    rates = np.asarray(data_rate_bps(loss, config.radio))
    radius, _, _ = coverage_radius_m(config, antenna)
    if radius is None or not ok.any():
        raise ValueError(f"the {antenna.upper()} can read no BD at all under this configuration")
    grid_step = float(d[1] - d[0])
    # the largest readable distance (the grid point after it, to be safe)
    r_max = max(radius, float(np.asarray(d)[np.flatnonzero(ok)[-1]]) + grid_step)
    return float(rates[ok].max()) * (1 + 1e-6), r_max


def lower_bound(config: Config, layout: Layout, antenna: str = "ma") -> LowerBound:
    """The lower bound on the mission time of ``layout`` with ``antenna``."""
    sc = config.scenario
    rate, r_max = _max_rate_and_radius(config, antenna)
    bd = np.asarray(layout.bd_xy_m, dtype=np.float64)
    start = np.array([sc.start_x_m, sc.start_y_m])
    pts = np.vstack([start[None], bd])
    dist = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    reduced = np.maximum(dist - 2.0 * r_max, 0.0)
    reduced[0, :] = np.maximum(dist[0, :] - r_max, 0.0)
    reduced[:, 0] = reduced[0, :]
    np.fill_diagonal(reduced, 0.0)
    to_start = dist[0, 1:]
    between = dist[1:, 1:]
    length = max(
        _mst_weight(reduced),
        # the farthest BD must be approached to within r_max
        float(np.max(to_start - r_max)),
        # any two BDs, in either order: min(|s p_i|, |s p_j|) + |p_i p_j| - 3 r_max
        float(np.max(np.minimum(to_start[:, None], to_start[None]) + between - 3.0 * r_max)),
        0.0,
    )
    read = float(np.sum(np.asarray(layout.data_bits, dtype=np.float64)) / rate)
    return LowerBound(
        fly_time_s=length / float(sc.speed_m_s),
        read_time_s=read,
        ma_time_s=0.0,
        distance_m=length,
        read_radius_m=r_max,
        max_rate_bps=rate,
    )
