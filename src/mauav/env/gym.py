"""Gymnasium adapter: a stateful ``gymnasium.Env`` over the jitted JAX environment.

Registered ids (after ``import mauav``): ``mauav/MAUAV-MA-v0`` and
``mauav/MAUAV-FPA-v0``. Keyword arguments: ``num_bds`` (K), ``side_m`` (L),
``preset``, ``layout_seed``, ``random_layouts``, ``max_steps``, ``overrides``
(``{"section.field": value}``) or a whole ``config``.

Actions outside [-1, 1] are clipped (as the JAX environment does); a NaN or
infinite action raises ``ValueError``. There is no auto-reset: call ``reset``
after ``terminated`` or ``truncated``, as Gymnasium expects.

``reset`` returns the info ``{"bds_read": 0, "all_read": False}``; every ``step``'s info holds the
step's distance, times, energy by part, the BDs served, the episode's totals so far, ``bds_read`` and
``all_read``, and at the episode's end (terminated or truncated) ``is_success`` (every BD read), the key
Stable-Baselines3's evaluation reads. ``render_mode="rgb_array"``: ``render()`` returns the area as an
RGB image [H, W, 3] uint8 (BDs read and unread, the path flown so far).

Latency: importing ``mauav.env`` switches JAX's CPU dispatch to synchronous
(see ``mauav.jax_setup``), which cuts a step's latency about fourfold; it takes
effect only if no JAX computation ran earlier in the process.
"""

from typing import Any, ClassVar

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium import spaces

from mauav.config import Config, preset
from mauav.env.core import DataCollectionEnv, make_env
from mauav.physics.antennas import DEFAULT_ANTENNA

_INFO_KEYS = (
    "distance_m",
    "fly_time_s",
    "ma_time_s",
    "read_time_s",
    "energy_j",
    "served",
    "episode_mission_time_s",
    "episode_distance_m",
    "episode_energy_j",
    "episode_bds_read",
    "all_read",
)


class GymnasiumEnv(gymnasium.Env):
    """The MA or FPA data-collection environment with Gymnasium's API (see docs/environment.md)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        antenna: str = DEFAULT_ANTENNA,
        num_bds: int = 20,
        side_m: float | None = None,
        preset_name: str = "paper",
        layout_seed: int = 0,
        random_layouts: bool = False,
        max_steps: int | None = None,
        overrides: dict[str, Any] | None = None,
        config: Config | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is invalid: allowed is None or 'rgb_array'")
        self.render_mode = render_mode
        self._path: list[np.ndarray] = []
        if config is None:
            changes: dict[str, Any] = {"scenario.num_bds": num_bds}
            if side_m is not None:
                changes["scenario.side_m"] = side_m
            if max_steps is not None:
                changes["mdp.max_steps"] = max_steps
            changes.update(overrides or {})
            config = preset(preset_name).with_overrides(changes)
        self.config = config
        self.jax_env, self.params = make_env(
            config, antenna, layout_seed=layout_seed, random_layouts=random_layouts
        )
        self.action_space = spaces.Box(-1.0, 1.0, (self.jax_env.action_dim,), np.float32)
        low = -1.0 if config.mdp.observation == "relative" else 0.0
        self.observation_space = spaces.Box(low, 1.0, (self.jax_env.obs_dim,), np.float32)
        self._packer = _StatePacker(self.jax_env, self.params)
        self._reset = jax.jit(self._packed_reset)
        self._step = jax.jit(self._packed_step)
        self._key = jax.random.PRNGKey(0)
        self._state: jax.Array | None = None

    # The adapter's latency is dominated by the number of arrays crossing the
    # jit boundary, so state, results and info each travel as one flat vector.
    def _packed_reset(self, key: jax.Array):
        obs, state = self.jax_env.reset_env(key, self.params)
        return obs, self._packer.pack(state)

    def _packed_step(self, packed: jax.Array, action: jax.Array):
        env, params = self.jax_env, self.params
        state = self._packer.unpack(packed)
        obs, state, reward, terminated, info = env.step_env(None, state, action, params)
        truncated = env.is_truncated(state, params)
        flags = jnp.stack([reward, terminated.astype(jnp.float32), truncated.astype(jnp.float32)])
        info_vec = jnp.concatenate([jnp.ravel(info[k]).astype(jnp.float32) for k in _INFO_KEYS])
        return self._packer.pack(state), obs, flags, info_vec

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._key = jax.random.PRNGKey(int(self.np_random.integers(0, 2**31 - 1)))
        self._key, sub = jax.random.split(self._key)
        obs, self._state = self._reset(sub)
        self._path = [self._uav_xy()] if self.render_mode is not None else []
        return np.asarray(obs), {"bds_read": 0, "all_read": False}

    def step(self, action: Any):
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        act = np.asarray(action, dtype=np.float32)
        if act.shape != self.action_space.shape:
            raise ValueError(f"action shape {act.shape} is invalid: expected {self.action_space.shape}")
        if not np.isfinite(act).all():
            raise ValueError(f"action {act.tolist()} contains NaN or infinity")
        self._state, obs, flags, info_vec = self._step(self._state, act)
        obs, flags, info_vec = np.asarray(obs), np.asarray(flags), np.asarray(info_vec)
        info = _unpack_info(info_vec, self.jax_env.num_bds)
        info["bds_read"] = int(info["episode_bds_read"])
        terminated, truncated = bool(flags[1]), bool(flags[2])
        if terminated or truncated:
            info["is_success"] = info["all_read"]
        if self.render_mode is not None:
            self._path.append(self._uav_xy())
        return obs, float(flags[0]), terminated, truncated, info

    def _uav_xy(self) -> np.ndarray:
        return np.asarray(self._packer.unpack(self._state).uav_xy_m, np.float64)

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: the area [0, L]^2 as an RGB image [H, W, 3] (uint8): unread BDs
        red, read BDs green, the path flown since ``reset`` blue. None without a render mode."""
        if self.render_mode is None or self._state is None:
            return None
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        state = self._packer.unpack(self._state)
        bd, read = np.asarray(state.layout.bd_xy_m), np.asarray(state.read)
        side = float(self.config.scenario.side_m)
        fig = Figure(figsize=(4, 4), dpi=80)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        ax.scatter(bd[~read, 0], bd[~read, 1], c="tab:red", marker="s", s=18, label="unread")
        ax.scatter(bd[read, 0], bd[read, 1], c="tab:green", marker="s", s=18, label="read")
        path = np.asarray(self._path)
        ax.plot(path[:, 0], path[:, 1], "-o", color="tab:blue", ms=3, lw=1)
        ax.set_xlim(0, side)
        ax.set_ylim(0, side)
        ax.set_aspect("equal")
        ax.set_title(f"{int(read.sum())} of {len(read)} BDs read, {len(path) - 1} steps", fontsize=9)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def _info_sizes(k: int) -> dict[str, int]:
    return {name: (4 if name == "energy_j" else k if name == "served" else 1) for name in _INFO_KEYS}


def _unpack_info(vec: np.ndarray, k: int) -> dict[str, Any]:
    info: dict[str, Any] = {}
    i = 0
    for name, size in _info_sizes(k).items():
        part = vec[i : i + size]
        if name in ("served", "all_read"):
            info[name] = part.astype(bool) if size > 1 else bool(part[0])
        else:
            info[name] = part if size > 1 else float(part[0])
        i += size
    return info


class _StatePacker:
    """Flattens an :class:`EnvState` into one float32 vector and back (exact for its values)."""

    def __init__(self, env: DataCollectionEnv, params) -> None:
        _, state = env.reset_env(jax.random.PRNGKey(0), params)
        leaves, self._treedef = jax.tree.flatten(state)
        self._specs = [(leaf.shape, leaf.dtype, int(np.prod(leaf.shape))) for leaf in leaves]

    def pack(self, state) -> jax.Array:
        return jnp.concatenate([jnp.ravel(leaf).astype(jnp.float32) for leaf in jax.tree.leaves(state)])

    def unpack(self, vec: jax.Array):
        leaves, i = [], 0
        for shape, dtype, size in self._specs:
            leaves.append(vec[i : i + size].reshape(shape).astype(dtype))
            i += size
        return jax.tree.unflatten(self._treedef, leaves)
