"""The generalist's training step: REINFORCE with POMO's shared baseline, on random layouts.

Training (Kwon et al., POMO, NeurIPS 2020; Kool et al. 2019): for each of B
random layouts, N rollouts are sampled; the shared baseline is their mean
mission time, and the loss is mean((T - b) / b * log pi) (the division makes
the step size the same for every L). Layouts draw K uniformly from
[k_min, k_max] (padded to a multiple of ``k_bucket``: a few compiled shapes),
L from [side_min_m, side_max_m], and the start from the square's four corners
(so the eight symmetries used at inference all start where training did).
No planner output is used anywhere. With ``multistart`` (POMO's multi-start)
each layout's rollouts instead serve a different BD first, one per padded
slot, and the forced first choice's log-probability is left out.
"""

from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax

from mauav.env.core import EnvParams
from mauav.generalist.decoding import SAMPLING
from mauav.generalist.gradients import OffsetGradient
from mauav.generalist.instances import Instance
from mauav.generalist.model import SCORE, Generalist


class TrainState(NamedTuple):
    variables: Any
    opt_state: Any
    iteration: jax.Array  # [] int32


def make_optimizer(learning_rate: float, max_grad_norm: float) -> optax.GradientTransformation:
    """Adam on gradients clipped to a global norm."""
    return optax.chain(optax.clip_by_global_norm(max_grad_norm), optax.adam(learning_rate))


@partial(
    jax.jit,
    static_argnames=(
        "model",
        "samples",
        "learning_rate",
        "max_grad_norm",
        "multistart",
        "gradient",
    ),
)
def train_step(
    model: Generalist,
    learning_rate: float,
    max_grad_norm: float,
    state: TrainState,
    insts: Instance,
    key: jax.Array,
    params: EnvParams,
    samples: int,
    multistart: bool = False,
    gradient: OffsetGradient = SCORE,
) -> tuple[TrainState, dict[str, jax.Array]]:
    """One REINFORCE step with the shared baseline over ``samples`` rollouts of each layout (with
    ``multistart``: over one rollout from each padded slot's BD as the first served). With a pathwise
    ``gradient`` (``gradients.py``) the offsets learn from the mission time's own gradient: loss + mean(T / b),
    b held fixed (the same scale as the REINFORCE term: both estimate the gradient of E[T] / b); a mixed one
    weights the offset's score term by its ``score_share`` a and the pathwise one by 1 - a."""
    count = insts.real.shape[0]
    sym = jnp.zeros((), jnp.int32)

    def loss(variables):
        def per_layout(inst, key):
            encoded = model.encode(variables, inst, sym)
            if multistart:
                k = inst.real.shape[0]
                firsts = jnp.where(inst.real, jnp.arange(k), -1)
                return jax.vmap(
                    lambda kk, f: model.fly(variables, inst, sym, encoded, kk, params, SAMPLING, f, gradient)
                )(jax.random.split(key, k), firsts)
            keys = jax.random.split(key, samples)
            return jax.vmap(
                lambda k: model.fly(variables, inst, sym, encoded, k, params, SAMPLING, -1, gradient)
            )(keys)

        out = jax.vmap(per_layout)(insts, jax.random.split(key, count))
        cost = out.mission_time_s  # [B, N]
        baseline = jax.lax.stop_gradient(jnp.mean(cost, axis=1, keepdims=True))
        advantage = jax.lax.stop_gradient((cost - baseline) / baseline)
        value = jnp.mean(advantage * out.log_prob)
        if gradient.pathwise:
            value = value + (1.0 - gradient.score_share) * jnp.mean(cost / baseline)
        return value, out

    (value, out), grads = jax.value_and_grad(loss, has_aux=True)(state.variables)
    updates, opt_state = make_optimizer(learning_rate, max_grad_norm).update(
        grads, state.opt_state, state.variables
    )
    variables = optax.apply_updates(state.variables, updates)
    metrics = {
        "loss": value,
        "mission_time_s": jnp.mean(out.mission_time_s),
        "best_of_samples_s": jnp.mean(jnp.min(out.mission_time_s, axis=1)),
        "all_read_fraction": jnp.mean(out.all_read),
        "grad_norm": optax.tree.norm(grads),
    }
    return TrainState(variables, opt_state, state.iteration + 1), metrics
