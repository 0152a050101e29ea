"""Probe environments for the agents (after Andy Jones' RL debugging probes).

Each is a tiny gymnax-style environment with auto-reset whose values are
known analytically, so a learner that gets them wrong is broken:

- ``constant``: one step, reward 1            -> Q = V = 1
- ``observation``: one step, obs = +-1, reward = obs -> Q(s) = V(s) = obs
- ``delayed``: two steps, reward 1 at the end -> V(s0) = gamma, V(s1) = 1
- ``action``: one step, reward = 1 - (a - 0.3)^2 -> best action 0.3
"""

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class ProbeState:
    obs: jax.Array
    t: jax.Array


class ProbeEnv:
    obs_dim = 1
    action_dim = 1

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def _first_obs(self, key):
        if self.kind == "observation":
            return jnp.where(jax.random.bernoulli(key), 1.0, -1.0)[None]
        return jnp.zeros(1)

    def reset(self, key, params=None):
        obs = self._first_obs(key)
        return obs, ProbeState(obs=obs, t=jnp.zeros((), jnp.int32))

    def step(self, key, state, action, params=None):
        a = jnp.clip(action[0], -1.0, 1.0)
        if self.kind == "constant":
            reward, terminated, next_obs = 1.0, True, jnp.zeros(1)
        elif self.kind == "observation":
            reward, terminated, next_obs = state.obs[0], True, jnp.zeros(1)
        elif self.kind == "delayed":
            reward = jnp.where(state.t == 1, 1.0, 0.0)
            terminated = state.t == 1
            next_obs = jnp.ones(1)
        else:
            reward, terminated, next_obs = 1.0 - (a - 0.3) ** 2, True, jnp.zeros(1)
        terminated = jnp.asarray(terminated)
        reset_obs, reset_state = self.reset(key)
        new_state = ProbeState(obs=next_obs, t=state.t + 1)
        state = jax.tree.map(lambda r, s: jnp.where(terminated, r, s), reset_state, new_state)
        info = {
            "final_observation": next_obs,
            "all_read": terminated,
            "episode_mission_time_s": jnp.zeros(()),
            "episode_distance_m": jnp.zeros(()),
        }
        obs = jnp.where(terminated, reset_obs, next_obs)
        return obs, state, jnp.asarray(reward, jnp.float32), terminated, jnp.asarray(False), info
