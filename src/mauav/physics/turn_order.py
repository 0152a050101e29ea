"""Order in which the MA serves the qualified BDs at one hover point (docs/physics.md reading 6).

The antenna starts at (theta_init, phi_init) and turns to each qualified BD
in turn. Three orders, all jit- and vmap-safe with K fixed:

- ``greedy`` (default): next = the remaining BD with the smallest turning time
  from the current pointing (ties: lowest index);
- ``index``: increasing BD index;
- ``optimal``: the order with the least total turning time, by Held-Karp
  dynamic programming over subsets (exact), for groups of at most
  ``ma.optimal_order_max`` BDs; larger groups fall back to greedy.

A sequence is a [K] int32 array of BD indices, padded with -1.
"""

import jax
import jax.numpy as jnp

from mauav.config import MAParams
from mauav.physics.reorientation import reorientation_energy_j, reorientation_time_s, turn_angles_rad


def _turn_cost(theta_from, phi_from, theta_to, phi_to, ma: MAParams):
    d_theta, d_phi = turn_angles_rad(theta_from, phi_from, theta_to, phi_to, ma)
    return reorientation_time_s(d_theta, d_phi, ma), reorientation_energy_j(d_theta, d_phi, ma)


def _sequential_order(theta, phi, mask, theta0, phi0, ma: MAParams, greedy: bool):
    """Greedy or index order; returns (sequence, total time [s], total energy [J])."""
    k = mask.shape[0]
    count = jnp.sum(mask)
    slots = jnp.arange(k)

    def body(carry):
        i, cur_theta, cur_phi, remaining, seq, t_sum, e_sum = carry
        if greedy:
            d_theta, d_phi = turn_angles_rad(cur_theta, cur_phi, theta, phi, ma)
            cost = reorientation_time_s(d_theta, d_phi, ma)
            idx = jnp.argmin(jnp.where(remaining, cost, jnp.inf))
        else:
            idx = jnp.argmax(remaining)
        # one-hot selection instead of gather/scatter: much faster on CPU under vmap
        hot = slots == idx
        next_theta = jnp.sum(jnp.where(hot, theta, 0.0))
        next_phi = jnp.sum(jnp.where(hot, phi, 0.0))
        t, e = _turn_cost(cur_theta, cur_phi, next_theta, next_phi, ma)
        return (
            i + 1,
            next_theta,
            jnp.where(jnp.isnan(next_phi), cur_phi, next_phi),  # a BD below leaves the azimuth as it was
            remaining & ~hot,
            jnp.where(slots == i, idx, seq),
            t_sum + t,
            e_sum + e,
        )

    # as many turns as BDs to serve: few at most hover points, so a while loop beats K fixed steps
    zero = jnp.zeros((), theta.dtype)
    init = (
        jnp.zeros((), jnp.int32),
        jnp.asarray(theta0, theta.dtype),
        jnp.asarray(phi0, phi.dtype),
        mask,
        -jnp.ones(k, jnp.int32),
        zero,
        zero,
    )
    _, _, _, _, seq, t_sum, e_sum = jax.lax.while_loop(lambda c: c[0] < count, body, init)
    return seq, t_sum, e_sum


def _held_karp_order(theta, phi, mask, theta0, phi0, ma: MAParams) -> jax.Array:
    """Exact least-time order of the first ``m = optimal_order_max`` qualified BDs."""
    k = mask.shape[0]
    m = min(ma.optimal_order_max, k)
    slots = jnp.argsort(~mask, stable=True)[:m]  # qualified BDs first, by index
    n = jnp.minimum(jnp.sum(mask), m)
    s_theta, s_phi = theta[slots], phi[slots]
    start, _ = _turn_cost(theta0, phi0, s_theta, s_phi, ma)  # [m]
    between, _ = _turn_cost(s_theta[:, None], s_phi[:, None], s_theta[None, :], s_phi[None, :], ma)
    bits = (1 << jnp.arange(m)).astype(jnp.int32)
    num_sets = 1 << m
    dp = jnp.full((num_sets, m), jnp.inf, dtype=start.dtype)

    def relax(subset, dp):
        in_set = (subset & bits) != 0  # [m]
        prev = dp[subset ^ bits]  # [m(j), m(i)]: best path over subset - {j} ending at i
        via = jnp.min(prev + between.T, axis=1)  # between.T[j, i] = cost i -> j
        single = subset == bits
        best = jnp.where(single, start, via)
        return dp.at[subset].set(jnp.where(in_set, best, jnp.inf))

    dp = jax.lax.fori_loop(1, num_sets, relax, dp)
    full = (jnp.int32(1) << n) - 1

    def back(step, carry):
        subset, last, seq = carry
        # position n-1-step holds `last`; find its predecessor
        pos = n - 1 - step
        seq = seq.at[pos].set(jnp.where(pos >= 0, last, seq[0]))
        rest = subset ^ (jnp.int32(1) << last)
        prev = jnp.argmin(dp[rest] + between[:, last])
        return rest, prev.astype(jnp.int32), seq

    last = jnp.argmin(dp[full]).astype(jnp.int32)
    local = -jnp.ones(m, jnp.int32)
    _, _, local = jax.lax.fori_loop(0, m, back, (full, last, local))
    local = jnp.where(jnp.arange(m) < n, local, -1)
    seq = jnp.where(local >= 0, slots[jnp.maximum(local, 0)], -1)
    return jnp.concatenate([seq, -jnp.ones(k - m, jnp.int32)]) if k > m else seq


def serve(
    theta: jax.Array, phi: jax.Array, mask: jax.Array, theta0: jax.Array, phi0: jax.Array, ma: MAParams
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Serve the qualified BDs (``mask``) from pointing (theta0, phi0) [rad].

    Returns the [K] sequence, the total turning time [s] and energy [J].
    """
    if ma.turn_order == "index":
        return _sequential_order(theta, phi, mask, theta0, phi0, ma, greedy=False)
    greedy = _sequential_order(theta, phi, mask, theta0, phi0, ma, greedy=True)
    if ma.turn_order == "greedy":
        return greedy
    exact_seq = _held_karp_order(theta, phi, mask, theta0, phi0, ma)
    exact = (exact_seq, *sequence_cost(exact_seq, theta, phi, theta0, phi0, ma))
    use_exact = jnp.sum(mask) <= ma.optimal_order_max
    return jax.tree.map(lambda a, b: jnp.where(use_exact, a, b), exact, greedy)


def sequence_cost(
    seq: jax.Array, theta: jax.Array, phi: jax.Array, theta0: jax.Array, phi0: jax.Array, ma: MAParams
) -> tuple[jax.Array, jax.Array]:
    """(total turning time [s], total turning energy [J]) of serving ``seq`` from (theta0, phi0)."""

    def turn(carry, k):
        cur_theta, cur_phi, t_sum, e_sum = carry
        valid = k >= 0
        to_theta, to_phi = theta[jnp.maximum(k, 0)], phi[jnp.maximum(k, 0)]
        t, e = _turn_cost(cur_theta, cur_phi, to_theta, to_phi, ma)
        new_phi = jnp.where(jnp.isnan(to_phi), cur_phi, to_phi)  # a BD below leaves the azimuth
        carry = (
            jnp.where(valid, to_theta, cur_theta),
            jnp.where(valid, new_phi, cur_phi),
            t_sum + jnp.where(valid, t, 0.0),
            e_sum + jnp.where(valid, e, 0.0),
        )
        return carry, None

    zero = jnp.zeros((), theta.dtype)
    start = (jnp.asarray(theta0, theta.dtype), jnp.asarray(phi0, phi.dtype), zero, zero)
    (_, _, t_sum, e_sum), _ = jax.lax.scan(turn, start, seq)
    return t_sum, e_sum
