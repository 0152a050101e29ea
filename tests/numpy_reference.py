"""An independent NumPy re-implementation of the paper's formulas (float64).

Written from the paper and docs/physics.md, not from the package, so that the JAX
functions are checked against a second reading of the same equations.
Numbers are the Table I defaults unless passed in.
"""

import math

import numpy as np

C = 3.0e8


def fspl_db(r, f_hz=2e9):
    return 20.0 * np.log10(4.0 * np.pi * r * f_hz / C)


def los_prob(theta_rad, a=9.61, b=0.16, literal=False):
    if literal:
        return 1.0 / (1.0 + a * np.exp(-b * (np.pi / 2 - theta_rad - a)))
    return 1.0 / (1.0 + a * np.exp(-b * (np.degrees(theta_rad) - a)))


def path_loss_db(d_h, H=30.0, g_tr=10.0, g_bd=0.0, eta_los=1.0, eta_nlos=20.0, literal=False):
    r = np.sqrt(d_h**2 + H**2)
    theta = np.arctan(H / np.maximum(d_h, 1e-300))
    p = los_prob(theta, literal=literal)
    l_los = 20 * np.log10(4 * np.pi * r * 2e9 / C / np.sqrt(10 ** (g_tr / 10) * 10 ** (g_bd / 10))) + eta_los
    l_nlos = l_los - eta_los + eta_nlos
    return p * l_los + (1 - p) * l_nlos


def received_powers_w(pl_db, xi_lin, p_c=1.0):
    h2 = 10 ** (-pl_db / 10)
    return p_c * h2, xi_lin * p_c * h2 * h2


def rate_bps(pl_db, xi_lin, p_c=1.0, B=20e6, n0_dbm=-100.0):
    n0_w = 10 ** ((n0_dbm - 30) / 10)
    h2 = 10 ** (-pl_db / 10)
    return B * np.log2(1 + xi_lin * p_c * h2**2 / n0_w)


def readable(pl_db, xi_lin, p_c=1.0, sen_tr_dbm=-100.0, sen_bd_dbm=-50.0):
    p_bd, p_tr = received_powers_w(pl_db, xi_lin, p_c)
    return (p_tr >= 10 ** ((sen_tr_dbm - 30) / 10)) & (p_bd >= 10 ** ((sen_bd_dbm - 30) / 10))


def ma_turn(d_theta, d_phi, wrap=False, v_t=math.pi, v_p=math.pi, p_base=2.0, zeta=0.05, kappa=0.03):
    d_theta, d_phi = np.abs(d_theta), np.abs(d_phi)
    if wrap:
        d_phi = np.minimum(d_phi, 2 * np.pi - d_phi)
    t = np.maximum(d_theta / v_t, d_phi / v_p)
    return t, (p_base + zeta * d_theta + kappa * d_phi) * t


def propulsion_w(v, with_solidity=True):
    mu, rho, s, A, omega, R = 0.012, 1.225, 0.1248, 0.1256, 400.0, 0.2
    W, iota, v_tip, v0, Xi = 7.84, 0.05, 80.0, 5.0463, 0.5009
    p0 = mu * rho * omega**3 * R**3 * A / 8 * (s if with_solidity else 1.0)
    p1 = (1 + iota) * W**1.5 / math.sqrt(2 * rho * A)
    return (
        p0 * (1 + 3 * v**2 / v_tip**2)
        + p1 * np.sqrt(np.sqrt(1 + v**4 / (4 * v0**4)) - v**2 / (2 * v0**2))
        + Xi * rho * s * A * v**3 / 2
    )
