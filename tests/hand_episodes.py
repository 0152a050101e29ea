"""Hand-built three-BD scenarios shared by the environment and CLI tests.

Layout (K = 3, L = 200 m, H = 30 m, paper preset):
    A = (60, 80) m, 0.2 Mbit;  B = (80, 80) m, 0.4 Mbit;  C = (150, 150) m, 0.5 Mbit.
"""

import math

import numpy as np

from mauav.config import preset
from mauav.env import Layout

BD_XY = np.array([[60.0, 80.0], [80.0, 80.0], [150.0, 150.0]])
DATA_MBIT = np.array([0.2, 0.4, 0.5])


def config(**overrides):
    return preset("paper").with_overrides({"scenario.num_bds": 3, **overrides})


def layout() -> Layout:
    return Layout(bd_xy_m=BD_XY.astype(np.float32), data_bits=(DATA_MBIT * 1e6).astype(np.float32))


THETA_10M = math.atan(30.0 / 10.0)  # elevation of a BD 10 m away: 1.2490 rad

# MA plan: hover at (70, 80), between A (10 m west, phi = pi) and B (10 m east, phi = 0),
# MA starting at B; then hover straight above C, MA starting straight down.
MA_PLAN = [
    {"x_m": 70.0, "y_m": 80.0, "theta_init": THETA_10M, "phi_init": 0.0},
    {"x_m": 150.0, "y_m": 150.0, "theta_init": math.pi / 2, "phi_init": 0.0},
]
# FPA plan: hover above A, above B, above C (the FPA reads only within 7.17 m).
FPA_PLAN = [{"x_m": 60.0, "y_m": 80.0}, {"x_m": 80.0, "y_m": 80.0}, {"x_m": 150.0, "y_m": 150.0}]

P_CRUISE_W = 40.6026  # P_f(10 m/s), see test_physics
P_HOVER_W = 56.2983  # P_f(0)
RATE_MA_0M = 72.159e6  # R at 0 m, MA (10 dBi): SNR 10.489 dB
RATE_MA_10M = 66.53e6  # R at 10 m, MA
RATE_FPA_0M = 21.672e6  # R at 0 m, FPA (5 dBi): SNR 0.489 dB

# MA, worked out:
#   step 1: fly sqrt(70^2 + 80^2) = 106.301 m -> 10.6301 s; read A, B at 10 m:
#           t_B = 0.4e6 / 66.53e6 = 6.012 ms, t_A = 3.006 ms; MA: start at B (no turn),
#           then A: dphi = pi, dtheta = 0 -> t = pi / pi = 1 s, E = (2 + 0.03 pi) * 1 = 2.0942 J
#   step 2: fly sqrt(80^2 + 70^2) = 106.301 m -> 10.6301 s; read C at 0 m: 0.5 / 72.159 = 6.929 ms
#   mission time = 21.2603 + 1 + 0.015947 = 22.2762 s; distance 212.603 m
#   energy: flight 40.6026 * 21.2603 = 863.22 J; hover 56.2983 * 1.015947 = 57.196 J;
#           comm 1 W * 0.015947 s = 0.015947 J; MA 2.0942 J
#   rewards: 50*2 - 10.6301 - 1 - 0.009018 = 88.3609; 50 + 500 - 10.6301 - 0.006929 = 539.3630
MA_EXPECT = {
    "distance_m": 2 * math.hypot(70, 80),
    "fly_time_s": 2 * math.hypot(70, 80) / 10.0,
    "ma_time_s": 1.0,
    "read_time_s": 0.2e6 / RATE_MA_10M + 0.4e6 / RATE_MA_10M + 0.5e6 / RATE_MA_0M,
    "ma_energy_j": 2.0 + 0.03 * math.pi,
    "mission_time_s": 22.2762,
    "rewards": [88.3609, 539.3630],
    "hover_points": 2,
}
# FPA, worked out:
#   fly 100 m (10 s), 20 m (2 s), sqrt(70^2 + 70^2) = 98.995 m (9.8995 s): 218.995 m, 21.8995 s
#   read at 0 m each: (0.2 + 0.4 + 0.5) / 21.672 = 50.757 ms; no MA
#   mission time = 21.8995 + 0.050757 = 21.9503 s
#   rewards: 50 - 10 - 0.009229 = 39.9908; 50 - 2 - 0.018457 = 47.9815;
#            50 + 500 - 9.8995 - 0.023071 = 540.0774
FPA_EXPECT = {
    "distance_m": 100.0 + 20.0 + math.hypot(70, 70),
    "read_time_s": 1.1e6 / RATE_FPA_0M,
    "mission_time_s": 21.9503,
    "rewards": [39.9908, 47.9815, 540.0774],
    "hover_points": 3,
}


def one_step_trajectory() -> dict:
    """The smallest mission file trajectory (``Trajectory.to_dict()`` fields): one step from (0, 0)
    to (10, 10) m reading one BD at (12, 10) m, for the viewer's input checks."""
    return {
        "positions_m": [[0.0, 0.0], [10.0, 10.0]],
        "served": [[True]],
        "bd_xy_m": [[12.0, 10.0]],
        "distance_m": [14.1],
        "fly_time_s": [1.4],
        "ma_time_s": [0.0],
        "read_time_s": [0.1],
        "energy_j": [[1.0, 2.0, 0.1, 0.0]],
    }
