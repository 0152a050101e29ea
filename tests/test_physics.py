"""Physics: hand arithmetic, a NumPy twin on random inputs, properties, jit/vmap."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import numpy_reference as ref
from mauav.config import MAParams, RotorParams, preset
from mauav.physics import (
    azimuth_rad,
    backscatter_efficiency_db,
    data_rate_bps,
    distance_3d_m,
    elevation_rad,
    free_space_loss_db,
    horizontal_distance_m,
    hover_power_w,
    mean_path_loss_db,
    meets_sensitivity,
    propulsion_power_w,
    reorientation_energy_j,
    reorientation_time_s,
    turn_angles_rad,
)
from mauav.physics.antennas import get_antenna
from mauav.physics.backscatter import bd_received_power_dbm, reader_received_power_dbm
from mauav.physics.start_pointing import least_turning_start, start_turn_times

RADIO = preset("paper").radio


# ---------------------------------------------------------------- hand arithmetic
def test_free_space_loss_at_30m_2ghz():
    # lambda = 3e8 / 2e9 = 0.15 m; 4 pi 30 / 0.15 = 2513.27; 20 log10(2513.27) = 68.0055 dB
    assert float(free_space_loss_db(30.0, 2e9)) == pytest.approx(68.0055, abs=1e-3)


def test_hover_power_with_and_without_solidity():
    # P0 = 0.012/8 * 1.225 * 0.1248 * 0.1256 * (400 * 0.2)^3 = 14.747 W
    # P1 = 1.05 * 7.84^1.5 / sqrt(2 * 1.225 * 0.1256) = 23.050 / 0.55473 = 41.551 W
    assert float(hover_power_w(RotorParams())) == pytest.approx(56.30, abs=0.02)
    # without s: P0 = 14.747 / 0.1248 = 118.17 W; + 41.55 = 159.72 W
    assert float(hover_power_w(RotorParams(p0_includes_solidity=False))) == pytest.approx(159.72, abs=0.02)


def test_propulsion_power_at_10m_s():
    # profile 14.747 (1 + 3*100/6400) = 15.438 W
    # induced 41.551 sqrt(sqrt(1 + 1e4/(4*5.0463^4)) - 100/(2*5.0463^2)) = 41.551 * 0.48981 = 20.352 W
    # parasite 0.5 * 0.5009 * 1.225 * 0.1248 * 0.1256 * 1000 = 4.8092 W  -> 40.60 W
    assert float(propulsion_power_w(10.0, RotorParams())) == pytest.approx(40.60, abs=0.02)


def test_xi_readings():
    # db-losses: -(2*0.5 + 0.5 + 2*0) = -1.5 dB; linear: 0.5^2 * 0.5 / 1^2 = 0.125 = -9.031 dB
    assert float(backscatter_efficiency_db(RADIO)) == pytest.approx(-1.5)
    db = RADIO.__class__(xi_model="db-losses")
    assert float(backscatter_efficiency_db(db)) == pytest.approx(-1.5)
    lin = preset("linear-griffin").radio
    assert float(backscatter_efficiency_db(lin)) == pytest.approx(10 * math.log10(0.125), abs=1e-5)


def test_link_directly_below_ma():
    # r = 30 m, theta = 90 deg -> rho_LoS ~ 1: L = 68.0055 - 10 + 1 = 59.0055 dB
    # P_BD = 30 dBm - 59.0055 = -29.0055 dBm; P_TR = -1.5 + 30 - 118.011 = -89.511 dBm
    loss = mean_path_loss_db(30.0, math.pi / 2, 10.0, RADIO)
    assert float(loss) == pytest.approx(59.0055, abs=1e-3)
    assert float(bd_received_power_dbm(loss, RADIO)) == pytest.approx(-29.0055, abs=1e-3)
    assert float(reader_received_power_dbm(loss, RADIO)) == pytest.approx(-89.511, abs=1e-3)
    # SNR 10.489 dB = 11.187 -> R = 20e6 log2(12.187) = 72.16 Mbit/s
    assert float(data_rate_bps(loss, RADIO)) == pytest.approx(72.16e6, rel=1e-3)


# ---------------------------------------------------------------- NumPy twin
@pytest.mark.parametrize("literal", [False, True])
@pytest.mark.parametrize("gain", [10.0, 5.0])
def test_path_loss_rate_and_constraints_match_numpy(literal, gain):
    rng = np.random.default_rng(0)
    d = rng.uniform(0.5, 300.0, size=500)
    radio = RADIO.__class__(los_model="paper-literal" if literal else "al-hourani")
    h = 30.0
    loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain, radio)
    expect = ref.path_loss_db(d, H=h, g_tr=gain, literal=literal)
    np.testing.assert_allclose(np.asarray(loss), expect, rtol=1e-5)
    xi = 10 ** (-1.5 / 10)
    np.testing.assert_allclose(np.asarray(data_rate_bps(loss, radio)), ref.rate_bps(expect, xi), rtol=2e-4)
    ok = np.asarray(meets_sensitivity(loss, radio))
    expect_ok = ref.readable(expect, xi)
    # float32 vs float64 may disagree only within a hair of the threshold
    _p_bd, p_tr = ref.received_powers_w(expect, xi)
    margin = np.abs(10 * np.log10(p_tr) + 30 - (-100.0))
    assert np.all((ok == expect_ok) | (margin < 1e-3))


def test_geometry_matches_numpy():
    rng = np.random.default_rng(1)
    uav = rng.uniform(0, 200, size=(300, 2))
    bd = rng.uniform(0, 200, size=(300, 2))
    d = horizontal_distance_m(uav, bd)
    np.testing.assert_allclose(np.asarray(d), np.hypot(*(bd - uav).T), rtol=1e-5)
    phi = np.asarray(azimuth_rad(uav, bd))
    expect = np.mod(np.arctan2(bd[:, 1] - uav[:, 1], bd[:, 0] - uav[:, 0]), 2 * np.pi)
    np.testing.assert_allclose(phi, expect, atol=1e-5)
    assert np.all((phi >= 0) & (phi < 2 * np.pi))


@pytest.mark.parametrize("wrap", [False, True])
def test_reorientation_matches_numpy(wrap):
    rng = np.random.default_rng(2)
    th0, th1 = rng.uniform(0, np.pi / 2, (2, 400))
    ph0, ph1 = rng.uniform(0, 2 * np.pi, (2, 400))
    ma = MAParams(azimuth_wrap=wrap)
    dt, dp = turn_angles_rad(th0, ph0, th1, ph1, ma)
    t_ref, e_ref = ref.ma_turn(th1 - th0, ph1 - ph0, wrap=wrap)
    np.testing.assert_allclose(np.asarray(reorientation_time_s(dt, dp, ma)), t_ref, rtol=1e-5)
    np.testing.assert_allclose(np.asarray(reorientation_energy_j(dt, dp, ma)), e_ref, rtol=1e-5)


@pytest.mark.parametrize("solidity", [True, False])
def test_propulsion_matches_numpy(solidity):
    v = np.linspace(0.0, 30.0, 61)
    got = np.asarray(propulsion_power_w(v, RotorParams(p0_includes_solidity=solidity)))
    np.testing.assert_allclose(got, ref.propulsion_w(v, solidity), rtol=1e-5)


# ---------------------------------------------------------------- properties
@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 500.0), st.floats(0.01, 100.0), st.booleans(), st.floats(0.0, 20.0))
def test_path_loss_grows_with_distance_for_fixed_los_state(d, extra, los, gain):
    # rho fixed at 1 (LoS) or 0 (NLoS): eta_nlos == eta_los makes rho irrelevant
    eta = 1.0 if los else 20.0
    radio = RADIO.__class__(eta_los_db=eta, eta_nlos_db=eta)
    h = 30.0
    l1 = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), gain, radio)
    l2 = mean_path_loss_db(distance_3d_m(d + extra, h), elevation_rad(d + extra, h), gain, radio)
    assert float(l2) >= float(l1) - 1e-4


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 400.0), st.floats(0.5, 100.0))
def test_rate_non_negative_and_falls_with_distance(d, extra):
    h = 30.0

    def rate(x):
        loss = mean_path_loss_db(distance_3d_m(x, h), elevation_rad(x, h), 10.0, RADIO)
        return float(data_rate_bps(loss, RADIO))

    assert rate(d) >= 0.0
    assert rate(d + extra) <= rate(d) * (1 + 1e-5)


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 1.5), st.floats(0, 6.28), st.floats(0, 1.5), st.floats(0, 6.28), st.booleans())
def test_reorientation_zero_for_no_turn_and_symmetric(t0, p0, t1, p1, wrap):
    ma = MAParams(azimuth_wrap=wrap)
    zero = reorientation_time_s(*turn_angles_rad(t0, p0, t0, p0, ma), ma)
    assert float(zero) == 0.0
    fwd = turn_angles_rad(t0, p0, t1, p1, ma)
    back = turn_angles_rad(t1, p1, t0, p0, ma)
    assert float(reorientation_time_s(*fwd, ma)) == pytest.approx(float(reorientation_time_s(*back, ma)))
    assert float(reorientation_energy_j(*fwd, ma)) == pytest.approx(float(reorientation_energy_j(*back, ma)))


def test_jit_and_vmap_agree_with_python_loop():
    config = preset("paper")

    def rate_at(uav_xy, bd_xy, cfg):
        d = horizontal_distance_m(uav_xy, bd_xy)
        h = cfg.scenario.altitude_m
        loss = mean_path_loss_db(distance_3d_m(d, h), elevation_rad(d, h), cfg.radio.gain_ma_dbi, cfg.radio)
        return data_rate_bps(loss, cfg.radio)

    rng = np.random.default_rng(3)
    uav = jnp.asarray(rng.uniform(0, 200, (16, 2)), dtype=jnp.float32)
    bd = jnp.asarray(rng.uniform(0, 200, (16, 2)), dtype=jnp.float32)
    batched = jax.jit(jax.vmap(rate_at, in_axes=(0, 0, None)))(uav, bd, config)
    loop = np.array([float(rate_at(uav[i], bd[i], config)) for i in range(16)])
    np.testing.assert_allclose(np.asarray(batched), loop, rtol=1e-5)


def _greedy_turning_np(theta, phi, start, cfg):
    """NumPy reference: total turning time [s] of serving every BD greedily (least turn next), starting
    pointed at BD ``start`` (docs/physics.md reading 6)."""
    ma = cfg.ma
    cur, left, total = start, set(range(len(theta))) - {start}, 0.0
    while left:
        cost = {j: ref.ma_turn(theta[j] - theta[cur], phi[j] - phi[cur], ma.azimuth_wrap)[0] for j in left}
        nxt = min(sorted(cost), key=cost.get)
        total += cost[nxt]
        cur = nxt
        left.remove(nxt)
    return total


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_least_turning_start_matches_numpy(seed):
    """physics.start_pointing: the start whose greedy serving turns least, against a NumPy brute force."""
    cfg = preset("paper")
    rng = np.random.default_rng(seed)
    xy = np.array([100.0, 100.0])
    bd = xy + rng.uniform(-40.0, 40.0, size=(6, 2))
    mask = np.array([True, True, False, True, True, True])
    d = np.hypot(*(bd - xy).T)
    theta = np.arctan2(cfg.scenario.altitude_m, d)
    phi = np.mod(np.arctan2(bd[:, 1] - xy[1], bd[:, 0] - xy[0]), 2 * np.pi)
    served = np.flatnonzero(mask)
    times = [_greedy_turning_np(theta[served], phi[served], i, cfg) for i in range(len(served))]
    got_theta, got_phi = least_turning_start(
        jnp.asarray(xy, jnp.float32), jnp.asarray(mask), jnp.asarray(bd, jnp.float32), cfg, get_antenna("ma")
    )
    # the start it points at (a reversed greedy path can tie: any start of least time will do)
    chosen = np.flatnonzero(
        np.isclose(theta, float(got_theta), atol=1e-5) & np.isclose(phi, float(got_phi), atol=1e-5)
    )
    assert len(chosen) == 1 and mask[chosen[0]]
    assert times[list(served).index(chosen[0])] <= min(times) + 1e-5
    t = np.asarray(start_turn_times(jnp.asarray(xy, jnp.float32), jnp.asarray(mask), jnp.asarray(bd), cfg,
                                    get_antenna("ma"))[2])  # fmt: skip
    np.testing.assert_allclose(t[served], times, rtol=1e-4, atol=1e-6)
    assert np.all(np.isinf(t[~mask]))


def test_the_least_turning_start_points_straight_down_at_a_bd_below():
    cfg = preset("paper")
    xy = jnp.array([50.0, 50.0])
    bd = jnp.array([[50.0, 50.0], [80.0, 50.0]])
    theta, phi = least_turning_start(xy, jnp.array([True, False]), bd, cfg, get_antenna("ma"))
    assert float(theta) == pytest.approx(np.pi / 2) and float(phi) == 0.0


def test_horizontal_distance_has_a_finite_gradient_where_it_is_zero():
    here = jnp.array([3.0, 4.0])
    assert float(horizontal_distance_m(here, jnp.array([0.0, 0.0]))) == pytest.approx(5.0)
    assert float(horizontal_distance_m(here, here)) == 0.0
    grad = jax.grad(lambda p: horizontal_distance_m(p, here))(here)
    assert np.all(np.asarray(grad) == 0.0)
    np.testing.assert_allclose(jax.grad(lambda p: horizontal_distance_m(p, jnp.zeros(2)))(here), [0.6, 0.8])
