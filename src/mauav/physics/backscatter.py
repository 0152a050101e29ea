"""Monostatic backscatter link budget, constraints C4/C5 and rate (paper Sec. II-C).

With |h|^2 = 10^(-Lbar/10) (docs/physics.md reading 3)::

    P_r^BD = P_c |h|^2,   P_r^TR = xi P_c |h|^4,
    R_k    = B log2(1 + xi P_c |h|^4 / N_0),   t_BC,k = S_k / R_k.

All powers are handled in dB(m) to keep |h|^4 ~ 1e-12 well inside float32.
"""

import jax.numpy as jnp
from jax.typing import ArrayLike

from mauav.config import RadioParams
from mauav.units import db_to_linear, linear_to_db, watt_to_dbm


def backscatter_efficiency_db(radio: RadioParams) -> jnp.ndarray:
    """xi [dB] (docs/physics.md reading 4; Griffin & Durgin 2009, xi = chi^2 M / Theta^2).

    - ``"given"`` (preset 'paper'): ``radio.xi_db`` (-1.5 dB by default).
    - ``"db-losses"``: chi, M, Theta read as losses in dB: ``-(2 chi + M + 2 Theta)``;
      Table I's (0.5, 0.5, 0) gives -1.5 dB.
    - ``"linear"`` (preset 'linear-griffin'): ``10 log10(chi^2 M / Theta^2)``;
      (0.5, 0.5, 1) gives -9.03 dB.
    """
    if radio.xi_model == "given":
        return jnp.asarray(radio.xi_db, dtype=jnp.float32)
    chi, m, theta = radio.polarization_mismatch, radio.modulation_factor, radio.on_object_penalty
    if radio.xi_model == "db-losses":
        return jnp.asarray(-(2.0 * chi + m + 2.0 * theta), dtype=jnp.float32)
    return linear_to_db(jnp.asarray(chi) ** 2 * m / jnp.asarray(theta) ** 2)


def bd_received_power_dbm(path_loss_db: ArrayLike, radio: RadioParams) -> jnp.ndarray:
    """P_r^BD = P_c |h|^2 [dBm]: carrier power reaching the BD."""
    return watt_to_dbm(radio.reader_power_w) - jnp.asarray(path_loss_db)


def bd_xi_db(radio: RadioParams, xi_db: ArrayLike | None = None) -> jnp.ndarray:
    """xi [dB] of each BD: its own ``xi_db`` where given (not NaN), else the radio's (reading 16).

    A BD's xi = chi^2 M_k / Theta^2 carries its modulation factor M_k, set by
    its two reflection coefficients; ``xi_db`` None: every BD has the radio's.
    """
    base = backscatter_efficiency_db(radio)
    if xi_db is None:
        return base
    xi_db = jnp.asarray(xi_db, jnp.float32)
    return jnp.where(jnp.isnan(xi_db), base, xi_db)


def reader_received_power_dbm(
    path_loss_db: ArrayLike, radio: RadioParams, xi_db: ArrayLike | None = None
) -> jnp.ndarray:
    """P_r^TR = xi P_c |h|^4 [dBm]: backscattered power reaching the reader (``xi_db``: per BD, optional)."""
    return bd_xi_db(radio, xi_db) + watt_to_dbm(radio.reader_power_w) - 2.0 * jnp.asarray(path_loss_db)


def snr_db(path_loss_db: ArrayLike, radio: RadioParams, xi_db: ArrayLike | None = None) -> jnp.ndarray:
    """xi P_c |h|^4 / N_0 [dB]: the SNR inside the rate formula."""
    return reader_received_power_dbm(path_loss_db, radio, xi_db) - radio.noise_dbm


def meets_sensitivity(
    path_loss_db: ArrayLike, radio: RadioParams, xi_db: ArrayLike | None = None
) -> jnp.ndarray:
    """C4 and C5 [bool]: P_r^TR >= P_sen^TR and P_r^BD >= P_sen^BD (xi enters C4 only)."""
    c4 = reader_received_power_dbm(path_loss_db, radio, xi_db) >= radio.reader_sensitivity_dbm
    c5 = bd_received_power_dbm(path_loss_db, radio) >= radio.bd_sensitivity_dbm
    return jnp.logical_and(c4, c5)


def data_rate_bps(path_loss_db: ArrayLike, radio: RadioParams, xi_db: ArrayLike | None = None) -> jnp.ndarray:
    """R_k = B log2(1 + SNR) [bit/s] (eqs. (9)-(10)); log1p keeps low SNRs accurate in float32."""
    snr = db_to_linear(snr_db(path_loss_db, radio, xi_db))
    return radio.bandwidth_hz * jnp.log1p(snr) / jnp.log(2.0)


def read_time_s(data_bits: ArrayLike, rate_bps: ArrayLike) -> jnp.ndarray:
    """t_BC,k = S_k / R_k [s] (constraint C1 met with equality)."""
    return jnp.asarray(data_bits) / jnp.asarray(rate_bps)
