"""Soft Actor-Critic (paper Algorithm 1; Haarnoja et al. 2018), fully jitted.

Read top to bottom: the hyperparameters, the training state, one gradient
update (critic, actor, temperature, target networks), one environment
iteration (act, step, store, update), and ``make_train``.

Equations (paper Sec. III-C; the objective with entropy is eq. (20)):

- critic target  y = r + gamma (1 - terminated) (min_i Q_target_i(s', a') - alpha log pi(a'|s')),
  a' ~ pi(.|s') (eq. (21)); the bootstrap goes through truncation but not termination;
- critic loss    sum_i E[(Q_i(s, a) - y)^2];
- actor loss     E[alpha log pi(a|s) - min_i Q_i(s, a)], a ~ pi(.|s) reparameterised (eq. (22));
- temperature    J(alpha) = E[-alpha (log pi(a|s) + H_target)], H_target = -dim(A) (eq. (23));
- targets        theta'_i <- tau theta_i + (1 - tau) theta'_i.

Beyond the paper (docs/study.md), all off by default: prior data, a
fixed set of transitions (a planner's mission) from which a share of every
batch is drawn (symmetric sampling as in RLPD, Ball et al. 2023); a
behaviour-cloning term  bc_weight E_s[|tanh(mu(s)) - a_guide(s)|^2]  added to the
actor loss over every sampled state s (as in TD3+BC, Fujimoto and Gu 2021, with
the demonstrator queried at the agent's own states as in DAgger, Ross et al.
2011); LayerNorm in the critics; learning rates of the actor and critics that
fall linearly to ``final_lr_fraction`` of their start over the run (a precise
deterministic policy at the end).
"""

from typing import Any

import jax
import jax.numpy as jnp
import optax
from flax import struct

from mauav.agents.common import (
    EpisodeStats,
    IterationMetrics,
    episode_stats_init,
    track_episodes,
)
from mauav.agents.networks import GaussianActor, TwinCritic, squashed_sample
from mauav.agents.replay import PriorData, Replay, replay_add, replay_init, replay_sample
from mauav.agents.sac_config import SACConfig
from mauav.config import ConfigError


@struct.dataclass
class SACState:
    """Everything a SAC run carries from one iteration to the next."""

    actor_params: Any
    critic_params: Any
    target_params: Any
    log_alpha: jax.Array
    actor_opt: Any
    critic_opt: Any
    alpha_opt: Any
    replay: Replay
    env_state: Any
    obs: jax.Array  # [num_envs, obs_dim]
    episodes: EpisodeStats
    key: jax.Array
    env_steps: jax.Array  # environment steps taken so far (all envs)
    prior: Replay | None = None  # the fixed prior transitions (reward scaled), with prior_data


def make_sac(config: SACConfig, env, env_params, prior: PriorData | None = None):
    """Build (init, iteration, act) for ``env``: pure functions of the train state.

    ``prior``: the prior transitions (unscaled rewards; ``terminated`` 1 where the
    mission ends) and guide, required with ``config.prior_data`` other than 'none'.
    """
    act_dim = env.action_dim
    obs_dim = env.obs_dim
    use_prior = config.prior_data != "none"
    if use_prior and prior is None:
        raise ConfigError(f"sac.prior_data = {config.prior_data!r} needs the prior transitions")
    if not use_prior and prior is not None:
        raise ConfigError("prior transitions were given but sac.prior_data = 'none'")
    if use_prior and config.bc_weight > 0 and prior.guide is None:
        raise ConfigError(f"sac.bc_weight = {config.bc_weight} needs a guide in the prior data")
    guide = prior.guide if use_prior else None
    if use_prior:
        scaled_prior = prior.transitions.replace(reward=prior.transitions.reward * config.reward_scale)
        prior_batch = (
            0
            if config.prior_fraction == 0  # the guide alone, no prior transitions in the batch
            else min(config.batch_size - 1, max(1, round(config.prior_fraction * config.batch_size)))
        )
    actor = GaussianActor(config.hidden, act_dim)
    critic = TwinCritic(config.hidden, config.critic_layer_norm)
    actor_tx = optax.adam(config.learning_rate(config.actor_lr))
    critic_tx = optax.adam(config.learning_rate(config.critic_lr))
    alpha_tx = optax.adam(config.alpha_lr)
    target_entropy = (
        -config.target_entropy_scale * act_dim if config.target_entropy is None else config.target_entropy
    )
    n = config.num_envs

    def init(key: jax.Array) -> SACState:
        k_actor, k_critic, k_env, key = jax.random.split(key, 4)
        dummy_obs = jnp.zeros((1, obs_dim))
        actor_params = actor.init(k_actor, dummy_obs)
        critic_params = critic.init(k_critic, dummy_obs, jnp.zeros((1, act_dim)))
        log_alpha = jnp.log(jnp.asarray(config.init_alpha, jnp.float32))
        obs, env_state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(k_env, n), env_params)
        return SACState(
            actor_params=actor_params,
            critic_params=critic_params,
            target_params=critic_params,
            log_alpha=log_alpha,
            actor_opt=actor_tx.init(actor_params),
            critic_opt=critic_tx.init(critic_params),
            alpha_opt=alpha_tx.init(log_alpha),
            replay=replay_init(config.buffer_size, obs_dim, act_dim),
            env_state=env_state,
            obs=obs,
            episodes=episode_stats_init(n),
            key=key,
            env_steps=jnp.zeros((), jnp.int32),
            prior=scaled_prior if use_prior else None,
        )

    def sample(ts: SACState, replay: Replay, size: jax.Array, key: jax.Array):
        """A batch: all online, or ``prior_batch`` prior transitions first, then online ones."""
        if not use_prior or prior_batch == 0:
            return replay_sample(replay, size, key, config.batch_size)
        k_prior, k_online = jax.random.split(key)
        prior = replay_sample(ts.prior, ts.prior.capacity, k_prior, prior_batch)
        online = replay_sample(replay, size, k_online, config.batch_size - prior_batch)
        return tuple(jnp.concatenate([p, o]) for p, o in zip(prior, online, strict=True))

    def update(ts: SACState, replay: Replay, size: jax.Array, key: jax.Array) -> tuple[SACState, jax.Array]:
        # ``ts`` carries no replay here (see ``learn``); the data come from ``replay``
        k_batch, k_next, k_pi = jax.random.split(key, 3)
        obs, action, reward, next_obs, terminated = sample(ts, replay, size, k_batch)
        alpha = jnp.exp(ts.log_alpha)

        # critic: regress both Q's on the soft Bellman target
        next_a, next_logp = squashed_sample(*actor.apply(ts.actor_params, next_obs), k_next)
        q_next = jnp.min(critic.apply(ts.target_params, next_obs, next_a), axis=0)
        target = reward + config.gamma * (1.0 - terminated) * (q_next - alpha * next_logp)
        target = jax.lax.stop_gradient(target)

        def critic_loss(params):
            q = critic.apply(params, obs, action)  # [2, B]
            return jnp.sum(jnp.mean((q - target[None]) ** 2, axis=1))

        loss_q, grads = jax.value_and_grad(critic_loss)(ts.critic_params)
        updates, critic_opt = critic_tx.update(grads, ts.critic_opt, ts.critic_params)
        critic_params = optax.apply_updates(ts.critic_params, updates)

        # actor: maximise min Q - alpha log pi through the reparameterised sample
        def actor_loss(params):
            mean, log_std = actor.apply(params, obs)
            a, logp = squashed_sample(mean, log_std, k_pi)
            q = jnp.min(critic.apply(critic_params, obs, a), axis=0)
            loss = config.actor_rl_weight * jnp.mean(alpha * logp - q)
            if guide is not None and config.bc_weight > 0:  # behaviour cloning toward the guide
                target, defined = guide(obs)
                error = jnp.sum((jnp.tanh(mean) - jax.lax.stop_gradient(target)) ** 2, axis=-1)
                loss = loss + config.bc_weight * jnp.mean(jnp.where(defined, error, 0.0))
            return loss, logp

        (loss_pi, logp), grads = jax.value_and_grad(actor_loss, has_aux=True)(ts.actor_params)
        updates, actor_opt = actor_tx.update(grads, ts.actor_opt, ts.actor_params)
        actor_params = optax.apply_updates(ts.actor_params, updates)

        # temperature: J(alpha) = E[-alpha (log pi + H_target)]
        logp = jax.lax.stop_gradient(logp)

        def alpha_loss(log_alpha):
            return jnp.mean(-jnp.exp(log_alpha) * (logp + target_entropy))

        loss_a, grad = jax.value_and_grad(alpha_loss)(ts.log_alpha)
        updates, alpha_opt = alpha_tx.update(grad, ts.alpha_opt, ts.log_alpha)
        log_alpha = optax.apply_updates(ts.log_alpha, updates)

        target_params = optax.incremental_update(critic_params, ts.target_params, config.tau)
        ts = ts.replace(
            actor_params=actor_params,
            critic_params=critic_params,
            target_params=target_params,
            log_alpha=log_alpha,
            actor_opt=actor_opt,
            critic_opt=critic_opt,
            alpha_opt=alpha_opt,
        )
        return ts, jnp.stack([loss_q, loss_pi, loss_a])

    def iteration(ts: SACState, t: jax.Array) -> tuple[SACState, IterationMetrics]:
        """Iteration ``t`` (global index, unbatched under vmap over seeds)."""
        key, k_act, k_rand, k_step, k_upd = jax.random.split(ts.key, 5)
        policy_a, _ = squashed_sample(*actor.apply(ts.actor_params, ts.obs), k_act)
        random_a = jax.random.uniform(k_rand, (n, act_dim), minval=-1.0, maxval=1.0)
        steps_before = t * n
        warmup = steps_before < config.learning_starts
        action = jnp.where(warmup, random_a, policy_a)
        next_obs, env_state, reward, terminated, truncated, info = jax.vmap(
            env.step, in_axes=(0, 0, 0, None)
        )(jax.random.split(k_step, n), ts.env_state, action, env_params)
        position = steps_before % config.buffer_size
        replay = replay_add(
            ts.replay,
            position,
            ts.obs,
            action,
            reward * config.reward_scale,
            info["final_observation"],
            terminated,
        )
        size = jnp.minimum(steps_before + n, config.buffer_size)
        episodes, finished = track_episodes(ts.episodes, reward, terminated, truncated, info)
        ts = ts.replace(
            replay=replay,
            env_state=env_state,
            obs=next_obs,
            episodes=episodes,
            key=key,
            env_steps=ts.env_steps + n,
        )

        # Only the learner's parameters pass through the cond (its predicate is unbatched, so
        # under vmap it stays a cond and the warm-up skips the updates).
        learner = ts.replace(replay=None, env_state=None)

        def learn(learner):
            keys = jax.random.split(k_upd, config.updates_per_iteration)
            learner, losses = jax.lax.scan(lambda lr, k: update(lr, replay, size, k), learner, keys)
            return learner, jnp.mean(losses, axis=0)

        ready = t >= config.first_update_iteration
        learner, losses = jax.lax.cond(ready, learn, lambda lr: (lr, jnp.zeros(3)), learner)
        ts = learner.replace(replay=replay, env_state=env_state)
        metrics = finished.with_learner(jnp.concatenate([losses, jnp.exp(ts.log_alpha)[None]]), ready)
        return ts, metrics

    def act(actor_params, obs: jax.Array, key: jax.Array | None = None) -> jax.Array:
        """Deterministic action tanh(mean) in [-1, 1]^d."""
        del key
        mean, _ = actor.apply(actor_params, obs)
        return jnp.tanh(mean)

    return init, iteration, act
