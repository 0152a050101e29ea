"""The data-collection MDP (paper Sec. III-B, eqs. (16)-(19)) as a gymnax environment.

State (16), action (17), move (18) and reward (19); one step (docs/physics.md readings 6-13):

1. the action in [-1, 1]^d is clipped and mapped to physical units by the antenna model:
   a_f in [0, 1], a_r in [0, 2 pi], and for the MA theta_init in [0, pi/2],
   phi_init in [0, 2 pi];
2. the UAV moves d_u = a_f d_max in direction a_r at speed v_u; a position
   outside [0, L]^2 is clipped to the square (default) or the move is rejected;
   the distance actually flown is charged (T_fly = distance / v_u);
3. at the new hover point every unread BD meeting C4 and C5 (MA pointed at it,
   or the omni FPA) is read completely, one after another with the full
   bandwidth: T_BC = sum S_k / R_k;
4. the antenna model turns: the MA starts at (theta_init, phi_init) and serves
   them in the configured order (greedy by default), T_MA and E_MA the sums of
   eqs. (13)-(14) over its turns; the FPA has no turns;
5. reward [s] = r_bs n_s + r_f [all read] - T_fly - T_MA - T_BC;
6. with ``scenario.return_to_start`` the step that reads the last BD also
   flies straight back to the start (charged as flight, reading 15);
7. terminated when all K are read (or the battery of C6 is spent, if set);
   truncated at ``mdp.max_steps``.
"""

from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from mauav.config import Config, preset
from mauav.env.gymnax_api import Environment, spaces
from mauav.env.layout import Layout, generate_layout, layout_from_seed, validate_layout
from mauav.exported import returnable
from mauav.physics.antennas import DEFAULT_ANTENNA, AntennaModel, get_antenna
from mauav.physics.backscatter import data_rate_bps, meets_sensitivity, read_time_s
from mauav.physics.channel import drawn_path_loss_db, mean_path_loss_db
from mauav.physics.energy import mission_energy
from mauav.physics.geometry import (
    azimuth_rad,
    distance_3d_m,
    elevation_rad,
    horizontal_distance_m,
    pointing_azimuth_rad,
)

TWO_PI = 2.0 * jnp.pi


class ObservedFields(NamedTuple):
    """What an observation says, by name (:meth:`DataCollectionEnv.observed_fields`)."""

    uav_xy_m: jax.Array  # [2] the UAV's position [m]
    read: jax.Array  # [K] bool: the BDs read so far
    idle_steps: jax.Array | None  # steps since the last read, capped at IDLE_CAP (with mdp.observe_idle)


IDLE_CAP = 3
"""With ``mdp.observe_idle`` the observation's last value is min(idle steps, IDLE_CAP) / IDLE_CAP."""


@struct.dataclass
class EnvParams:
    """Everything a step needs besides the state: the configuration and the fixed layout."""

    config: Config
    layout: Layout  # the fixed layout; ignored when random_layouts
    random_layouts: bool = struct.field(pytree_node=False, default=False)
    channel_draws: jax.Array | None = None
    """[max_steps, 2, K] one Monte Carlo draw of the channel (``env.uncertainty``): per step and BD a
    U(0, 1) draw deciding LoS and a standard normal for shadowing (docs/physics.md reading 17). None:
    the mean channel of the paper, as every plan and training sees it."""


@returnable  # an output of programs kept on disk (``mauav.exported``)
@struct.dataclass
class EnvState:
    """UAV position, read flags, the episode's layout and the running mission totals."""

    uav_xy_m: jax.Array  # [2] position [m]
    read: jax.Array  # [K] bool: BD data collected
    layout: Layout
    time: jax.Array  # steps taken in this episode
    mission_time_s: jax.Array  # T_fly + T_MA + T_BC so far [s]
    distance_m: jax.Array  # distance flown so far [m]
    energy_j: jax.Array  # [4] flight, hover, comm, MA energy so far [J]
    hover_points: jax.Array  # number of steps that read at least one BD
    battery_empty: jax.Array  # bool: C6 violated (only when a battery is set)
    idle_steps: jax.Array  # consecutive steps (up to now) that read no BD


def initial_state(uav_xy_m: jax.Array, read: jax.Array, layout: Layout) -> EnvState:
    """The state before the first step: the UAV at ``uav_xy_m`` [m], the BDs ``read`` [K] (bool) already
    read (none in the paper's episode; padding in a padded layout), every mission total zero."""
    zero = jnp.zeros((), jnp.float32)
    return EnvState(
        uav_xy_m=jnp.asarray(uav_xy_m, jnp.float32),
        read=read,
        layout=layout,
        time=jnp.zeros((), jnp.int32),
        mission_time_s=zero,
        distance_m=zero,
        energy_j=jnp.zeros(4, jnp.float32),
        hover_points=jnp.zeros((), jnp.int32),
        battery_empty=jnp.zeros((), bool),
        idle_steps=jnp.zeros((), jnp.int32),
    )


class PhysicalAction(struct.PyTreeNode):
    """An action in physical units: a_f [-], a_r [rad], theta_init [rad], phi_init [rad].

    ``target_x_m``, ``target_y_m`` [m], when finite, are the exact point the move
    reaches (a plan's hover point; a_f and a_r then only describe it): float32
    rounding of a_f and a_r cannot move a planned hover point. NaN: move by a_f, a_r.
    """

    a_f: jax.Array
    a_r: jax.Array
    theta_init: jax.Array
    phi_init: jax.Array
    target_x_m: jax.Array = struct.field(default_factory=lambda: jnp.float32(jnp.nan))
    target_y_m: jax.Array = struct.field(default_factory=lambda: jnp.float32(jnp.nan))


def move_to(here_xy_m, target_xy_m, theta_init, phi_init, config: Config) -> PhysicalAction:
    """The action that flies from ``here_xy_m`` exactly to ``target_xy_m`` [m] (a_f, a_r describe the move)."""
    delta = target_xy_m - here_xy_m
    still = jnp.all(delta == 0.0)  # no move: a_f = 0, a_r = 0, and a finite gradient (the double where)
    delta = jnp.where(still, jnp.array([1.0, 0.0], delta.dtype), delta)
    a_f = jnp.where(still, 0.0, jnp.minimum(jnp.hypot(delta[0], delta[1]) / config.scenario.max_move_m, 1.0))
    a_r = jnp.where(still, 0.0, jnp.mod(jnp.arctan2(delta[1], delta[0]), TWO_PI))
    return PhysicalAction(a_f, a_r, theta_init, phi_init, target_xy_m[0], target_xy_m[1])


class DataCollectionEnv(Environment[EnvState, EnvParams]):
    """The UAV with one antenna model collecting data from K backscatter devices.

    Build it with :func:`make_env`, which takes K from the configuration.

    Args:
        num_bds: K, fixed at construction (it sets the array shapes).
        antenna: a registered antenna name or an :class:`~mauav.physics.antennas.AntennaModel`;
            the MA's action is (a_f, a_r, theta_init, phi_init), the FPA's (a_f, a_r).
    """

    def __init__(
        self, num_bds: int = 20, antenna: "str | AntennaModel" = DEFAULT_ANTENNA, observe_idle: bool = False
    ) -> None:
        super().__init__()
        if not isinstance(num_bds, int) or num_bds < 1:
            raise ValueError(f"num_bds = {num_bds!r} is invalid: allowed is an integer >= 1")
        self.num_bds = num_bds
        self.antenna: AntennaModel = get_antenna(antenna)
        self.observe_idle = bool(observe_idle)

    def __eq__(self, other: object) -> bool:
        """Environments built alike are equal, so jitted functions that take one as a static argument
        reuse their compiled code: keyed by identity, a long process that builds an env per layout
        compiled anew for each and ran out of memory maps (LLVM "Cannot allocate memory")."""
        return type(other) is type(self) and self._identity() == other._identity()

    def __hash__(self) -> int:
        return hash((type(self), self._identity()))

    def _identity(self) -> tuple:
        return (self.num_bds, self.antenna, self.observe_idle)

    # ------------------------------------------------------------------ params
    @property
    def default_params(self) -> EnvParams:
        config = preset("paper").with_overrides(
            {"scenario.num_bds": self.num_bds, "mdp.observe_idle": self.observe_idle}
        )
        return self.make_params(config)

    def make_params(
        self,
        config: Config,
        layout: Layout | None = None,
        layout_seed: int = 0,
        random_layouts: bool = False,
    ) -> EnvParams:
        """Params for ``config`` with a given layout, the layout of ``layout_seed``, or a fresh one per episode."""
        if config.scenario.num_bds != self.num_bds:
            raise ValueError(
                f"scenario.num_bds = {config.scenario.num_bds} but this environment was built for K = {self.num_bds}"
            )
        if config.mdp.observe_idle != self.observe_idle:
            raise ValueError(
                f"mdp.observe_idle = {config.mdp.observe_idle} but this environment was built with "
                f"observe_idle = {self.observe_idle} (build both with make_env)"
            )
        if layout is None:
            layout = layout_from_seed(layout_seed, config.scenario)
        layout = validate_layout(layout, config.scenario)
        return EnvParams(config=config, layout=layout, random_layouts=random_layouts)

    @property
    def name(self) -> str:
        return f"MAUAV-{self.antenna.label}"

    @property
    def action_dim(self) -> int:
        return self.antenna.action_dim

    @property
    def obs_dim(self) -> int:
        return 3 * self.num_bds + 2 + self.observe_idle

    def action_space(self, params: EnvParams | None = None) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (self.action_dim,), jnp.float32)

    def observation_space(self, params: EnvParams | None = None) -> spaces.Box:
        relative = params is not None and params.config.mdp.observation == "relative"
        return spaces.Box(-1.0 if relative else 0.0, 1.0, (self.obs_dim,), jnp.float32)

    # ------------------------------------------------------------------ reset
    def reset_env(self, key: jax.Array, params: EnvParams) -> tuple[jax.Array, EnvState]:
        scenario = params.config.scenario
        layout = generate_layout(key, scenario) if params.random_layouts else params.layout
        start = jnp.array([scenario.start_x_m, scenario.start_y_m], jnp.float32)
        state = initial_state(start, jnp.zeros(self.num_bds, bool), layout)
        return self.get_obs(state, params), state

    # ------------------------------------------------------------------ step
    def to_physical(
        self, action: jax.Array, state: EnvState | None = None, params: EnvParams | None = None
    ) -> PhysicalAction:
        """Map an agent action in [-1, 1]^d (clipped first) to physical units.

        With ``mdp.action = "polar"`` (the paper's, eq. (17)) the first two values are
        a_f and a_r / 2 pi; with ``"target"`` they are the hover point (x, y) / L, which
        the move reaches exactly (``state`` and ``params`` are then needed for a_f, a_r).
        """
        u = jnp.clip(jnp.asarray(action, jnp.float32), -1.0, 1.0)
        unit = 0.5 * (u + 1.0)  # [0, 1]
        theta_init, phi_init = self.antenna.pointing(unit[2:])
        if params is None or params.config.mdp.action == "polar":
            return PhysicalAction(unit[0], TWO_PI * unit[1], theta_init, phi_init)
        if state is None:
            raise ValueError('mdp.action = "target" needs the state to map an action')
        target = unit[:2] * params.config.scenario.side_m
        return move_to(state.uav_xy_m, target, theta_init, phi_init, params.config)

    def from_physical(self, act: PhysicalAction, params: EnvParams) -> jax.Array:
        """The agent action in [-1, 1]^d of a physical action (the inverse of :meth:`to_physical`).

        With ``mdp.action = "target"`` the action's exact target must be finite.
        """
        pointing = self.antenna.unit_pointing(act.theta_init, act.phi_init)
        if params.config.mdp.action == "polar":
            head = jnp.stack([jnp.clip(act.a_f, 0.0, 1.0), jnp.mod(act.a_r, TWO_PI) / TWO_PI])
        else:
            head = jnp.stack([act.target_x_m, act.target_y_m]) / params.config.scenario.side_m
        unit = jnp.concatenate([head, pointing]).astype(jnp.float32)
        return jnp.clip(2.0 * unit - 1.0, -1.0, 1.0)

    def step_env(
        self, key: jax.Array, state: EnvState, action: jax.Array, params: EnvParams
    ) -> tuple[jax.Array, EnvState, jax.Array, jax.Array, dict[str, Any]]:
        return self.step_physical(state, self.to_physical(action, state, params), params)

    def step_physical(
        self, state: EnvState, act: PhysicalAction, params: EnvParams
    ) -> tuple[jax.Array, EnvState, jax.Array, jax.Array, dict[str, Any]]:
        """One transition from a physical action (no auto-reset); returns obs, state, reward, terminated, info."""
        cfg = params.config
        sc = cfg.scenario
        # -- move (docs/physics.md reading 9)
        d_u = jnp.clip(act.a_f, 0.0, 1.0) * sc.max_move_m
        target = state.uav_xy_m + d_u * jnp.stack([jnp.cos(act.a_r), jnp.sin(act.a_r)])
        exact = jnp.stack([act.target_x_m, act.target_y_m]).astype(jnp.float32)
        target = jnp.where(jnp.all(jnp.isfinite(exact)), exact, target)
        inside = jnp.all((target >= 0.0) & (target <= sc.side_m))
        if cfg.mdp.move_mode == "clip":
            new_xy = jnp.clip(target, 0.0, sc.side_m)
        else:
            new_xy = jnp.where(inside, target, state.uav_xy_m)
        flown_m = horizontal_distance_m(state.uav_xy_m, new_xy)
        fly_time_s = flown_m / sc.speed_m_s

        # -- who is read (docs/physics.md reading 7)
        layout = state.layout
        served, theta, phi, d_h, t_read = self._link(state, new_xy, params)
        read_time = jnp.sum(t_read)

        # -- antenna turns (docs/physics.md reading 6; none for a fixed antenna; no azimuth below). Not
        # differentiated: the serving order is discrete and its loop has no reverse mode, so a gradient of the
        # mission time (the generalist's pathwise offsets) sees flight and reading, not turning.
        sequence, ma_time, ma_energy = self.antenna.reorient(
            *jax.lax.stop_gradient(
                (theta, pointing_azimuth_rad(d_h, phi), served, act.theta_init, act.phi_init)
            ),
            cfg,
        )

        read = state.read | served
        n_served = jnp.sum(served)
        all_read = jnp.all(read)

        # -- the flight home after the last read (docs/physics.md reading 15)
        hover_xy = new_xy
        if sc.return_to_start:
            home = jnp.array([sc.start_x_m, sc.start_y_m], jnp.float32)
            finishing = all_read & ~jnp.all(state.read)
            return_m = jnp.where(finishing, horizontal_distance_m(new_xy, home), 0.0)
            new_xy = jnp.where(finishing, home, new_xy)
            flown_m = flown_m + return_m
            fly_time_s = flown_m / sc.speed_m_s
        else:
            return_m = jnp.zeros((), jnp.float32)

        # -- accounting (docs/physics.md reading 13)
        energy = mission_energy(fly_time_s, read_time, ma_time, ma_energy, cfg)
        step_energy = jnp.stack([energy.flight_j, energy.hover_j, energy.comm_j, energy.ma_j])
        step_time = fly_time_s + ma_time + read_time
        energy_so_far = state.energy_j + step_energy
        battery_empty = state.battery_empty
        if sc.battery_j is not None:
            battery_empty = jnp.sum(energy_so_far) > sc.battery_j

        # -- reward (docs/physics.md reading 10), plus the optional potential-based shaping
        reward = (
            cfg.mdp.reward_per_bd * n_served
            + cfg.mdp.reward_finish * all_read.astype(jnp.float32)
            - step_time
        )
        before = self._potential(horizontal_distance_m(state.uav_xy_m, layout.bd_xy_m), state.read, cfg)
        reward = reward + cfg.mdp.gamma * self._potential(d_h, read, cfg) - before  # w = 0: adds nothing
        new_state = EnvState(
            uav_xy_m=new_xy,
            read=read,
            layout=layout,
            time=state.time + 1,
            mission_time_s=state.mission_time_s + step_time,
            distance_m=state.distance_m + flown_m,
            energy_j=energy_so_far,
            hover_points=state.hover_points + (n_served > 0).astype(jnp.int32),
            battery_empty=battery_empty,
            idle_steps=jnp.where(n_served > 0, 0, state.idle_steps + 1),
        )
        terminated = all_read | battery_empty
        info = {
            "distance_m": flown_m,
            "fly_time_s": fly_time_s,
            "ma_time_s": ma_time,
            "read_time_s": read_time,
            "energy_j": step_energy,  # [4] flight, hover, comm, MA
            "served": served,  # [K] BDs read in this step
            "sequence": sequence,  # [K] MA turn order, -1 padded
            "pointing_rad": jnp.stack(  # initial pointing (theta_init, phi_init) [rad]; 0 if fixed
                [jnp.clip(act.theta_init, 0.0, 0.5 * jnp.pi), jnp.mod(act.phi_init, TWO_PI)]
            ).astype(jnp.float32),
            "hover_xy_m": hover_xy,
            "return_m": return_m,  # the flight home after the last read [m] (scenario.return_to_start)
            "move_rejected": jnp.logical_and(~inside, cfg.mdp.move_mode == "reject"),
            "all_read": all_read,
            "battery_empty": battery_empty,
            "episode_mission_time_s": new_state.mission_time_s,
            "episode_distance_m": new_state.distance_m,
            "episode_energy_j": jnp.sum(energy_so_far),
            "episode_bds_read": jnp.sum(read),
        }
        if sc.return_to_start:  # the UAV may be home again: observe from where it is
            phi, d_h = azimuth_rad(new_xy, layout.bd_xy_m), horizontal_distance_m(new_xy, layout.bd_xy_m)
        obs = self._observation(new_xy, read, phi, d_h, cfg, new_state.idle_steps)
        return obs, new_state, reward.astype(jnp.float32), terminated, info

    def link_state(
        self, state: EnvState, xy_m: jax.Array, params: EnvParams
    ) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
        """At hover point ``xy_m``: (served [K] bool, theta [K] rad, phi [K] rad, read time [K] s).

        ``served`` are the unread BDs that meet C4 and C5 there (docs/physics.md reading 7);
        the read time is S_k / R_k for them and 0 for the others.
        """
        served, theta, phi, _, t_read = self._link(state, xy_m, params)
        return served, theta, phi, t_read

    def _link(self, state: EnvState, xy_m: jax.Array, params: EnvParams):
        cfg = params.config
        sc = cfg.scenario
        layout = state.layout
        d_h = horizontal_distance_m(xy_m, layout.bd_xy_m)  # [K]
        theta = elevation_rad(d_h, sc.altitude_m)
        phi = azimuth_rad(xy_m, layout.bd_xy_m)
        gain = self.antenna.gain_dbi(cfg)
        if params.channel_draws is None:
            loss_db = mean_path_loss_db(distance_3d_m(d_h, sc.altitude_m), theta, gain, cfg.radio)
        else:  # a Monte Carlo world: this step's drawn link to every BD
            draw = params.channel_draws[jnp.minimum(state.time, params.channel_draws.shape[0] - 1)]
            loss_db = drawn_path_loss_db(
                distance_3d_m(d_h, sc.altitude_m), theta, gain, cfg.radio, draw[0], draw[1]
            )
        served = meets_sensitivity(loss_db, cfg.radio, layout.xi_db) & ~state.read
        rate = data_rate_bps(loss_db, cfg.radio, layout.xi_db)
        # a BD not read may have no rate at all: divide by 1 there, so S / 0 = inf cannot reach a gradient
        t_read = jnp.where(served, read_time_s(layout.data_bits, jnp.where(served, rate, 1.0)), 0.0)
        return served, theta, phi, d_h, t_read

    def is_terminated(self, state: EnvState, params: EnvParams) -> jax.Array:
        return jnp.all(state.read) | state.battery_empty

    def is_truncated(self, state: EnvState, params: EnvParams) -> jax.Array:
        """Step limit reached without the episode having terminated (docs/physics.md reading 11)."""
        return (state.time >= params.config.mdp.max_steps) & ~self.is_terminated(state, params)

    # ------------------------------------------------------------------ observation
    def get_obs(self, state: EnvState, params: EnvParams, key: jax.Array | None = None) -> jax.Array:
        """[x/L, y/L, read flags (K), azimuths/2pi (K), horizontal distances/d_max (K)] (docs/physics.md reading 12)."""
        bd = state.layout.bd_xy_m
        phi = azimuth_rad(state.uav_xy_m, bd)
        d_h = horizontal_distance_m(state.uav_xy_m, bd)
        return self._observation(state.uav_xy_m, state.read, phi, d_h, params.config, state.idle_steps)

    def observed_fields(self, obs: jax.Array, params: EnvParams) -> "ObservedFields":
        """The named fields of one observation [obs_dim] that :meth:`get_obs` wrote: the one place
        that knows the observation's layout (an expert acting on replayed observations reads these,
        never indices)."""
        k = self.num_bds
        idle = jnp.round(obs[-1] * IDLE_CAP) if params.config.mdp.observe_idle else None
        return ObservedFields(
            uav_xy_m=obs[:2] * params.config.scenario.side_m, read=obs[2 : 2 + k] >= 0.5, idle_steps=idle
        )

    @staticmethod
    def _observation(xy_m, read, phi, d_h, cfg, idle_steps) -> jax.Array:
        sc = cfg.scenario
        head = [xy_m / sc.side_m, read.astype(jnp.float32)]
        tail = [jnp.minimum(idle_steps, IDLE_CAP)[None] / IDLE_CAP] if cfg.mdp.observe_idle else []
        if cfg.mdp.observation == "relative":
            scale = d_h / sc.max_move_m
            obs = jnp.concatenate([*head, scale * jnp.cos(phi), scale * jnp.sin(phi), *tail])
            return jnp.clip(obs, -1.0, 1.0).astype(jnp.float32)
        obs = jnp.concatenate([*head, phi / TWO_PI, d_h / sc.max_move_m, *tail])
        return jnp.clip(obs, 0.0, 1.0).astype(jnp.float32)

    @staticmethod
    def _potential(d_h: jax.Array, read: jax.Array, cfg: Config) -> jax.Array:
        """Phi = -w (distance to the nearest unread BD) / v_u [s]; 0 once every BD is read."""
        nearest = jnp.min(jnp.where(read, jnp.inf, d_h))
        nearest = jnp.where(jnp.all(read), 0.0, nearest)
        return -cfg.mdp.shaping * nearest / cfg.scenario.speed_m_s

    @partial(jax.jit, static_argnames=("self",))
    def jit_step_physical(self, state: EnvState, act: PhysicalAction, params: EnvParams):
        """Jitted :meth:`step_physical` (used by plans and planners)."""
        return self.step_physical(state, act, params)


def make_env(
    config: Config,
    antenna: "str | AntennaModel" = DEFAULT_ANTENNA,
    layout: Layout | None = None,
    layout_seed: int = 0,
    random_layouts: bool = False,
) -> tuple[DataCollectionEnv, EnvParams]:
    """The environment of ``config`` with ``antenna``, and its params: the one way to build both.

    K comes from ``config.scenario.num_bds``. The layout is ``layout``, else the
    layout of ``layout_seed``; with ``random_layouts`` every episode draws its own.
    """
    env = DataCollectionEnv(config.scenario.num_bds, antenna, config.mdp.observe_idle)
    return env, env.make_params(config, layout, layout_seed, random_layouts)
