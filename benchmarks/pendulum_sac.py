"""External reference: our SAC on gymnax Pendulum-v1 (slow; outside CI).

Usage: python benchmarks/pendulum_sac.py [--steps 20000] [--seeds 3]

Goal: mean episode return of -250 or better within 20,000 steps (published
SAC results reach about -150 to -200). Prints the return of the last
training episodes and of 10 deterministic evaluation episodes per seed.
"""

import argparse
import time

import gymnax
import jax
import jax.numpy as jnp
import numpy as np

from mauav.agents.sac import SACConfig
from mauav.agents.train import make_train


class PendulumForAgents:
    """gymnax Pendulum-v1 with actions in [-1, 1] and the info keys our agents record."""

    def __init__(self) -> None:
        self.env, self.params = gymnax.make("Pendulum-v1")
        self.obs_dim, self.action_dim = 3, 1

    def reset(self, key, params=None):
        return self.env.reset(key, self.params)

    def step(self, key, state, action, params=None):
        obs, state, reward, terminated, truncated, info = self.env.step(key, state, 2.0 * action, self.params)
        zero = jnp.zeros(())
        info = {
            "final_observation": info["final_observation"],
            "all_read": jnp.zeros((), bool),
            "episode_mission_time_s": zero,
            "episode_distance_m": zero,
        }
        return obs, state, reward, terminated, truncated, info


def evaluate(env: PendulumForAgents, act, actor_params, key, episodes: int = 10) -> float:
    def episode(key):
        obs, state = env.reset(key)

        def body(carry, k):
            obs, state = carry
            a = act(actor_params, obs[None], None)[0]
            obs, state, r, *_ = env.step(k, state, a)
            return (obs, state), r

        return jax.lax.scan(body, (obs, state), jax.random.split(key, 200))[1].sum()

    return float(jnp.mean(jax.vmap(episode)(jax.random.split(key, episodes))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    env = PendulumForAgents()
    config = SACConfig(
        total_steps=args.steps,
        num_envs=1,
        updates_per_step=1.0,
        learning_starts=1000,
        hidden=(256, 256),
        reward_scale=1.0,
        init_alpha=1.0,
        buffer_size=args.steps,
    )
    trainer = make_train(config, env, None, log_interval_steps=2000)
    keys = jnp.stack([jax.random.PRNGKey(s) for s in range(args.seeds)])
    t0 = time.perf_counter()
    state, metrics = jax.jit(jax.vmap(trainer.train))(keys)
    jax.block_until_ready(metrics)
    wall = time.perf_counter() - t0
    m = jax.tree.map(np.asarray, metrics)
    curve = m.return_sum / np.maximum(m.episodes, 1)
    print(
        f"SAC on gymnax Pendulum-v1, {args.steps} steps, {args.seeds} seeds vmapped, 256-256, UTD 1: {wall:.0f} s"
    )
    for s in range(args.seeds):
        params = jax.tree.map(lambda x, s=s: x[s], state.actor_params)
        ev = evaluate(env, trainer.act, params, jax.random.PRNGKey(100 + s))
        print(
            f"seed {s}: training return by 2k steps {np.round(curve[s]).astype(int).tolist()}; "
            f"deterministic evaluation over 10 episodes {ev:.1f}"
        )
    print(f"mean of the last window over seeds: {curve[:, -1].mean():.1f} (goal: -250 or better)")


if __name__ == "__main__":
    main()
