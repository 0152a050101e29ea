"""Scenario configuration: frozen, validated dataclasses that are also JAX pytrees.

One configuration mechanism serves the whole package: the
presets, the TOML scenario files and the command-line overrides all build the
same :class:`Config`. Every Table I value is a field with its unit and source;
every reading of the paper (docs/physics.md, "Readings of the paper") is a named
option (a *meta* field, static under ``jax.jit``) with the default given there.

Numeric fields are pytree leaves, so a jitted function can take a ``Config``
as an ordinary argument and a change of a number does not recompile; option
fields (strings, booleans, the number of BDs K, which fixes array shapes) are
static and part of the tree structure.

Validation runs on construction whenever the values are concrete Python
numbers; inside ``jit``/``vmap`` the leaves are tracers or placeholders and
are not checked again.
"""

import dataclasses
import difflib
import math
import numbers
import sys
import typing
from typing import Any

__all__ = [
    "OPTION_VALUES",
    "PRESETS",
    "Config",
    "ConfigError",
    "MAParams",
    "MDPParams",
    "RadioParams",
    "RotorParams",
    "ScenarioParams",
    "preset",
]


MAX_BDS = 2_000
"""The largest K the package accepts (the planner's candidate sets grow with K)."""


class ConfigError(ValueError):
    """A configuration value, key, preset or file is invalid (one-line message)."""


def _is_concrete_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


_REGISTERED: set[type] = set()
_PENDING: set[type] = set()


def _register(cls: type) -> None:
    import jax

    names = [f.name for f in dataclasses.fields(cls)]
    meta = [n for n in names if n in cls._META]
    data = [n for n in names if n not in cls._META]
    jax.tree_util.register_dataclass(cls, data_fields=data, meta_fields=meta)
    _REGISTERED.add(cls)


class _RegisterWhenJaxLoads:
    """A one-shot import hook: the config classes built before JAX was imported become pytrees the
    moment ``import jax`` finishes (so building, and refusing, a configuration never starts JAX)."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != "jax":
            return None
        import importlib.util

        sys.meta_path.remove(self)
        spec = importlib.util.find_spec("jax")
        if spec is None or spec.loader is None:
            return spec
        run = spec.loader.exec_module

        def exec_module(module: Any) -> None:
            run(module)
            for cls in sorted(_PENDING - _REGISTERED, key=lambda c: c.__name__):
                _register(cls)
            _PENDING.clear()

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def _ensure_pytree(cls: type) -> None:
    """Register ``cls`` as a JAX pytree, now if JAX is loaded, else as soon as it loads.

    Fields listed in ``cls._META`` (options and shape-defining integers) are
    static; all other fields are leaves. No instance can reach JAX before JAX
    is imported, so registering then is always in time; a bad configuration
    value is refused without starting JAX (a usage error answers at once).
    """
    if cls in _REGISTERED or cls in _PENDING:
        return
    if "jax" in sys.modules:
        _register(cls)
        return
    if not any(isinstance(f, _RegisterWhenJaxLoads) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterWhenJaxLoads())
    _PENDING.add(cls)


def _pytree_config(cls: type) -> type:
    """Make ``cls`` a frozen dataclass that is a JAX pytree (registered when first built)."""
    return dataclasses.dataclass(frozen=True)(cls)


class _Section:
    """Shared validation helpers of the configuration sections."""

    _SECTION: typing.ClassVar[str] = ""
    _META: typing.ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        for name, allowed in OPTION_VALUES.get(self._SECTION, {}).items():
            value = getattr(self, name)
            if value not in allowed:
                self._fail(name, value, f"one of {', '.join(map(repr, allowed))}")
        self._validate()
        _ensure_pytree(type(self))  # after validation: a bad value is refused before JAX starts

    def _validate(self) -> None:  # overridden by sections with numeric rules
        pass

    def _fail(self, name: str, value: Any, allowed: str) -> typing.NoReturn:
        raise ConfigError(f"{self._SECTION}.{name} = {value!r} is invalid: allowed is {allowed}")

    def _check(self, name: str, ok: typing.Callable[[float], bool], allowed: str) -> None:
        value = getattr(self, name)
        if not _is_concrete_number(value):
            return
        if not math.isfinite(float(value)) or not ok(float(value)):
            self._fail(name, value, allowed)

    def _positive(self, *names: str) -> None:
        for name in names:
            self._check(name, lambda v: v > 0, "a finite number > 0")

    def _non_negative(self, *names: str) -> None:
        for name in names:
            self._check(name, lambda v: v >= 0, "a finite number >= 0")

    def _finite(self, *names: str) -> None:
        for name in names:
            self._check(name, lambda v: True, "a finite number")

    def _between(self, low: float, high: float, *names: str, low_open: bool = True) -> None:
        """A physical range: every value a number in (low, high] (or [low, high]); keeps float32 finite."""
        bracket = "(" if low_open else "["
        for name in names:
            self._check(
                name,
                lambda v: (v > low if low_open else v >= low) and v <= high,
                f"a number in {bracket}{low:g}, {high:g}]",
            )


OPTION_VALUES: dict[str, dict[str, tuple[Any, ...]]] = {
    "radio": {
        "los_model": ("al-hourani", "paper-literal"),
        "xi_model": ("given", "db-losses", "linear"),
        "los_state": ("mean", "drawn"),
    },
    "ma": {
        "azimuth_wrap": (False, True),
        "turn_order": ("greedy", "index", "optimal"),
    },
    "scenario": {"return_to_start": (False, True), "position_error_model": ("gaussian", "disc")},
    "rotor": {"p0_includes_solidity": (True, False)},
    "mdp": {
        "move_mode": ("clip", "reject"),
        "observation": ("paper", "relative"),
        "action": ("polar", "target"),
        "observe_idle": (False, True),
    },
}
"""Allowed values of every option (the readings of docs/physics.md), by section and field."""


@_pytree_config
class ScenarioParams(_Section):
    """Geometry and traffic of the data-collection mission (paper Table I, Sec. IV)."""

    _SECTION = "scenario"
    _META = ("num_bds", "return_to_start", "position_error_model")

    num_bds: int = 20
    """K [-]: number of backscatter devices (Table I). Static: it fixes array shapes."""
    side_m: float = 200.0
    """L [m]: side of the square target area (Table I)."""
    altitude_m: float = 30.0
    """H [m]: fixed UAV flying height (Table I)."""
    speed_m_s: float = 10.0
    """v_u [m/s]: UAV cruise speed (Table I)."""
    start_x_m: float = 0.0
    """UAV start x [m]: the parking station at (0, 0) (Sec. IV)."""
    start_y_m: float = 0.0
    """UAV start y [m] (Sec. IV)."""
    data_min_mbit: float = 0.1
    """Lower bound of S_k ~ U[min, max] [Mbit] (Sec. IV)."""
    data_max_mbit: float = 0.5
    """Upper bound of S_k [Mbit] (Sec. IV)."""
    battery_j: float | None = None
    """E_tot [J] of constraint C6; None = unlimited (the paper gives no value, docs/physics.md reading 13)."""
    return_to_start: bool = False
    """The mission ends back at the start: after the last read the UAV flies straight home, and that
    flight counts in the mission's time and energy (off: the paper's mission, docs/physics.md reading 15)."""
    position_error_m: float = 0.0
    """sigma [m] of each BD's true position about the layout's (nominal) one, drawn once per mission by a
    Monte Carlo evaluation (``mauav simulate --draws``); planners and policies see only the nominal
    positions (0: the paper's known positions, docs/physics.md reading 17)."""
    position_error_model: str = "gaussian"
    """How the position error is drawn: 'gaussian' (sigma per axis) or 'disc' (uniform in a disc of
    radius position_error_m)."""

    def _validate(self) -> None:
        if (
            not isinstance(self.num_bds, int)
            or isinstance(self.num_bds, bool)
            or not 1 <= self.num_bds <= MAX_BDS
        ):
            self._fail("num_bds", self.num_bds, f"an integer in [1, {MAX_BDS}]")
        self._positive("side_m", "altitude_m", "speed_m_s", "data_min_mbit", "data_max_mbit")
        self._between(0.1, 1e5, "side_m")
        self._between(0.1, 1e4, "altitude_m")
        self._between(0.01, 200.0, "speed_m_s")
        self._between(1e-6, 1e6, "data_min_mbit", "data_max_mbit")
        for name in ("start_x_m", "start_y_m"):
            self._check(name, lambda v: 0.0 <= v, "a position inside [0, side_m]")
        if _is_concrete_number(self.side_m):
            for name in ("start_x_m", "start_y_m"):
                self._check(name, lambda v: v <= self.side_m, f"a position inside [0, {self.side_m}]")
        if _is_concrete_number(self.data_min_mbit) and _is_concrete_number(self.data_max_mbit):
            if self.data_min_mbit > self.data_max_mbit:
                self._fail(
                    "data_min_mbit",
                    self.data_min_mbit,
                    f"a value <= data_max_mbit = {self.data_max_mbit!r} (bounds out of order)",
                )
        if self.battery_j is not None:
            self._positive("battery_j")
            self._between(0.0, 1e12, "battery_j")
        self._between(0.0, 1e4, "position_error_m", low_open=False)

    @property
    def max_move_m(self) -> Any:
        """d_max = sqrt(2) L [m]: the longest move of one step (Sec. III-B)."""
        return self.side_m * math.sqrt(2.0)


@_pytree_config
class RadioParams(_Section):
    """Channel and monostatic backscatter link budget (Sec. II-B, II-C, Table I)."""

    _SECTION = "radio"
    _META = ("los_model", "xi_model", "los_state")

    carrier_freq_hz: float = 2.0e9
    """f_c [Hz]: carrier frequency (Table I); lambda = c / f_c."""
    los_a: float = 9.61
    """varrho [-]: urban LoS-probability constant a (Table I, Al-Hourani 2014)."""
    los_b: float = 0.16
    """beta [-]: urban LoS-probability constant b (Table I)."""
    eta_los_db: float = 1.0
    """eta_LoS [dB]: excess loss of a LoS link (Table I)."""
    eta_nlos_db: float = 20.0
    """eta_NLoS [dB]: excess loss of a NLoS link (Table I)."""
    gain_ma_dbi: float = 10.0
    """G_TR [dBi] of the directional movable antenna (Table I)."""
    gain_fpa_dbi: float = 5.0
    """G_TR [dBi] of the omni fixed-position antenna baseline (Sec. IV)."""
    gain_bd_dbi: float = 0.0
    """G_BD [dBi]: BD antenna gain (Table I)."""
    reader_power_w: float = 1.0
    """P_c = P_BC [W]: reader carrier / transmission power (Table I)."""
    bandwidth_hz: float = 20.0e6
    """B [Hz]: bandwidth per BD (Table I)."""
    noise_dbm: float = -100.0
    """N_0 [dBm]: total noise power in B (Table I)."""
    reader_sensitivity_dbm: float = -100.0
    """P_sen^TR [dBm]: reader sensitivity, constraint C4 (Table I)."""
    bd_sensitivity_dbm: float = -50.0
    """P_sen^BD [dBm]: BD sensitivity, constraint C5 (Table I)."""
    polarization_mismatch: float = 0.5
    """chi (Table I): a loss in dB under xi_model='db-losses', linear under 'linear'."""
    modulation_factor: float = 0.5
    """M (Table I): a loss in dB under xi_model='db-losses', linear under 'linear'."""
    on_object_penalty: float = 0.0
    """Theta (Table I): a penalty in dB under 'db-losses', linear (>0) under 'linear'."""
    xi_db: float = -1.5
    """xi [dB]: backscatter efficiency used when xi_model='given' (docs/physics.md reading 4)."""
    los_model: str = "al-hourani"
    """LoS probability: 'al-hourani' (elevation in degrees, default) or 'paper-literal'."""
    xi_model: str = "given"
    """How xi is obtained: 'given' (xi_db), 'db-losses' or 'linear' (chi^2 M / Theta^2)."""
    los_state: str = "mean"
    """The channel of a Monte Carlo draw: 'mean' (the paper's LoS-probability-weighted loss) or 'drawn'
    (per BD and step, LoS with the LoS probability, else NLoS; docs/physics.md reading 17). Planning and
    a single simulation always use the mean."""
    shadowing_db: float = 0.0
    """sigma [dB] of a log-normal shadowing term drawn per BD and step in a Monte Carlo draw (0: none)."""

    def _validate(self) -> None:
        self._positive("carrier_freq_hz", "reader_power_w", "bandwidth_hz", "los_a", "los_b")
        self._between(1e6, 1e12, "carrier_freq_hz")
        self._between(1e-9, 1e6, "reader_power_w")
        self._between(1.0, 1e12, "bandwidth_hz")
        self._between(1e-6, 1e3, "los_a", "los_b")
        self._between(
            -300.0,
            300.0,
            "eta_los_db",
            "eta_nlos_db",
            "gain_ma_dbi",
            "gain_fpa_dbi",
            "gain_bd_dbi",
            "noise_dbm",
            "reader_sensitivity_dbm",
            "bd_sensitivity_dbm",
            "xi_db",
            low_open=False,
        )
        self._between(0.0, 60.0, "shadowing_db", low_open=False)
        if self.xi_model == "linear":
            self._positive("polarization_mismatch", "modulation_factor", "on_object_penalty")
        else:
            self._finite("polarization_mismatch", "modulation_factor", "on_object_penalty")


@_pytree_config
class MAParams(_Section):
    """Movable-antenna reorientation time and power (Sec. II-D, eqs. (13)-(14))."""

    _SECTION = "ma"
    _META = ("azimuth_wrap", "turn_order", "optimal_order_max")

    base_power_w: float = 2.0
    """P_base [W]: power to start and sustain an antenna movement (Table I)."""
    zeta_w_per_rad: float = 0.05
    """zeta [W/rad]: power per radian of elevation change (Table I)."""
    kappa_w_per_rad: float = 0.03
    """kappa [W/rad]: power per radian of azimuth change (Table I)."""
    elev_speed_rad_s: float = math.pi
    """v_theta [rad/s]: maximum elevation angular speed (Table I)."""
    azim_speed_rad_s: float = math.pi
    """v_phi [rad/s]: maximum azimuth angular speed (Table I)."""
    azimuth_wrap: bool = False
    """Turn the short way round (|dphi| <= pi) if True; default as printed (docs/physics.md reading 6)."""
    turn_order: str = "greedy"
    """Order of the BDs served at a hover point: 'greedy' (default), 'index' or 'optimal'."""
    optimal_order_max: int = 8
    """Largest group ordered exactly under turn_order='optimal'; bigger groups use greedy."""

    def _validate(self) -> None:
        self._positive("elev_speed_rad_s", "azim_speed_rad_s")
        self._non_negative("base_power_w", "zeta_w_per_rad", "kappa_w_per_rad")
        self._between(1e-3, 1e3, "elev_speed_rad_s", "azim_speed_rad_s")
        self._between(0.0, 1e6, "base_power_w", "zeta_w_per_rad", "kappa_w_per_rad", low_open=False)
        if not isinstance(self.optimal_order_max, int) or not 1 <= self.optimal_order_max <= 12:
            self._fail("optimal_order_max", self.optimal_order_max, "an integer in [1, 12]")


@_pytree_config
class RotorParams(_Section):
    """Rotary-wing propulsion power model (eqs. (11)-(12); Zeng et al. 2019; Table I)."""

    _SECTION = "rotor"
    _META = ("p0_includes_solidity",)

    tip_speed_m_s: float = 80.0
    """v_tip [m/s]: rotor blade tip speed (Table I prints rad/s; it is a speed)."""
    induced_velocity_m_s: float = 5.0463
    """v_0 [m/s]: mean rotor-induced velocity in hover (Table I)."""
    radius_m: float = 0.2
    """R [m]: rotor radius (Table I)."""
    disc_area_m2: float = 0.1256
    """A [m^2]: rotor disc area (Table I)."""
    solidity: float = 0.1248
    """s [-]: rotor solidity (Table I)."""
    weight_n: float = 7.84
    """W [N]: UAV weight (Table I)."""
    profile_drag: float = 0.012
    """mu [-]: profile drag coefficient (Table I)."""
    fuselage_drag_ratio: float = 0.5009
    """Xi [-]: fuselage drag ratio (Table I)."""
    blade_angular_velocity_rad_s: float = 400.0
    """omega [rad/s]: blade angular velocity (Table I)."""
    induced_power_factor: float = 0.05
    """iota [-]: incremental correction factor to induced power (Table I)."""
    air_density_kg_m3: float = 1.225
    """epsilon [kg/m^3]: air density (Table I)."""
    p0_includes_solidity: bool = True
    """P0 = (mu/8) rho s A omega^3 R^3 if True (Zeng 2019, default); the paper's literal P0 without s if False."""

    def _validate(self) -> None:
        self._positive(
            "tip_speed_m_s",
            "induced_velocity_m_s",
            "radius_m",
            "disc_area_m2",
            "solidity",
            "weight_n",
            "blade_angular_velocity_rad_s",
            "air_density_kg_m3",
        )
        self._non_negative("profile_drag", "fuselage_drag_ratio", "induced_power_factor")
        self._between(1e-3, 1e4, "tip_speed_m_s", "induced_velocity_m_s", "blade_angular_velocity_rad_s")
        self._between(1e-4, 1e3, "radius_m", "disc_area_m2", "solidity", "air_density_kg_m3")
        self._between(1e-3, 1e6, "weight_n")
        self._between(0.0, 1e3, "profile_drag", "fuselage_drag_ratio", "induced_power_factor", low_open=False)


@_pytree_config
class MDPParams(_Section):
    """Reward and episode settings of the MDP (Sec. III-B, Table I, docs/physics.md readings 9-11)."""

    _SECTION = "mdp"
    _META = ("move_mode", "max_steps", "observation", "action", "observe_idle")

    reward_per_bd: float = 50.0
    """r_bs [s]: reward per BD read in a step (Table I)."""
    reward_finish: float = 500.0
    """r_f [s]: bonus when the last BD is read (Table I)."""
    gamma: float = 0.99
    """Discount factor [-] (Table I)."""
    max_steps: int = 50
    """Step limit after which an episode is truncated (docs/physics.md reading 11). Static: it sets scan lengths."""
    move_mode: str = "clip"
    """'clip' the new position to the square (default) or 'reject' the move (docs/physics.md reading 9)."""
    observation: str = "paper"
    """'paper': azimuths as phi / 2 pi (reading 12); 'relative': each BD's displacement (dx, dy) / d_max
    instead of (phi / 2 pi, d / d_max), with no jump across the +x direction (docs/study.md)."""
    action: str = "polar"
    """'polar': the paper's move (a_f, a_r) of eq. (17)-(18) (reading 9); 'target': the first two action
    values are the hover point (x, y) / L itself, reached exactly (a_f and a_r follow from it;
    docs/study.md)."""
    observe_idle: bool = False
    """Append one observation value: the consecutive steps that read no BD, min(n, 3) / 3 (0 in the paper's
    observation, which has no memory: a deterministic policy that misses a BD may repeat the miss forever)."""
    shaping: float = 0.0
    """w [-] of the potential-based shaping gamma Phi(s') - Phi(s), Phi = -w (distance to the nearest
    unread BD) / v_u [s]; 0 (default) is the paper's reward (Ng et al. 1999: the optimal policy is unchanged)."""

    def _validate(self) -> None:
        self._finite("reward_per_bd", "reward_finish")
        self._between(-1e6, 1e6, "reward_per_bd", "reward_finish", low_open=False)
        self._check("gamma", lambda v: 0.0 <= v <= 1.0, "a number in [0, 1]")
        self._between(0.0, 100.0, "shaping", low_open=False)
        if (
            not isinstance(self.max_steps, int)
            or isinstance(self.max_steps, bool)
            or not 1 <= self.max_steps <= 100_000
        ):
            self._fail("max_steps", self.max_steps, "an integer in [1, 100000]")


SECTIONS: dict[str, type] = {
    "scenario": ScenarioParams,
    "radio": RadioParams,
    "ma": MAParams,
    "rotor": RotorParams,
    "mdp": MDPParams,
}


@_pytree_config
class Config:
    """The full, resolved configuration of a scenario."""

    _META = ()

    scenario: ScenarioParams = dataclasses.field(default_factory=ScenarioParams)
    radio: RadioParams = dataclasses.field(default_factory=RadioParams)
    ma: MAParams = dataclasses.field(default_factory=MAParams)
    rotor: RotorParams = dataclasses.field(default_factory=RotorParams)
    mdp: MDPParams = dataclasses.field(default_factory=MDPParams)

    def __post_init__(self) -> None:
        _ensure_pytree(type(self))

    def with_overrides(self, overrides: dict[str, Any]) -> "Config":
        """Return a copy with ``{"section.field": value}`` overrides applied.

        Values may be strings (as typed on a command line); they are parsed to
        the field's type. Unknown keys raise :class:`ConfigError` with the
        closest valid key.
        """
        grouped: dict[str, dict[str, Any]] = {}
        for key, value in overrides.items():
            section, _, name = key.partition(".")
            _check_key(section, name, key)
            grouped.setdefault(section, {})[name] = coerce_field(SECTIONS[section], name, value, key)
        changes = {
            section: dataclasses.replace(getattr(self, section), **values)
            for section, values in grouped.items()
        }
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain dict (JSON/TOML-ready); a None battery is left out."""
        out: dict[str, dict[str, Any]] = {}
        for section in SECTIONS:
            values = dataclasses.asdict(getattr(self, section))
            out[section] = {k: v for k, v in values.items() if v is not None}
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], base: "Config | None" = None) -> "Config":
        """Build a config from a nested dict; a top-level ``preset`` picks the base."""
        data = dict(data)
        name = data.pop("preset", None)
        config = preset(name) if name is not None else (base or cls())
        flat: dict[str, Any] = {}
        for section, values in data.items():
            if section not in SECTIONS:
                raise ConfigError(_unknown_message(section, [*list(SECTIONS), "preset"], "section"))
            if not isinstance(values, dict):
                raise ConfigError(f"[{section}] must be a table of key = value pairs")
            for name_, value in values.items():
                flat[f"{section}.{name_}"] = value
        return config.with_overrides(flat)


def _unknown_message(key: str, valid: list[str], what: str) -> str:
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    hint = f"; did you mean {close[0]!r}?" if close else f"; valid: {', '.join(valid)}"
    return f"unknown {what} {key!r}{hint}"


def _all_keys() -> list[str]:
    return [f"{s}.{f.name}" for s, c in SECTIONS.items() for f in dataclasses.fields(c)]


def _check_key(section: str, name: str, key: str) -> None:
    if section not in SECTIONS or name not in {f.name for f in dataclasses.fields(SECTIONS[section])}:
        raise ConfigError(_unknown_message(key, _all_keys(), "key"))


def coerce_field(cls: type, name: str, value: Any, key: str) -> Any:
    """Parse ``value`` (possibly a command-line string) to the type of dataclass field ``cls.name``.

    Used for the scenario sections and for the agents' hyperparameters alike;
    ``key`` (e.g. ``"sac.hidden"``) names the field in error messages.
    """
    hint = typing.get_type_hints(cls)[name]
    if typing.get_origin(hint) is tuple:
        item = typing.get_args(hint)[0]
        if isinstance(value, str):
            text = value.strip().strip("[]()")
            parts = [p for p in text.replace(",", " ").split() if p]
        elif isinstance(value, list | tuple):
            parts = list(value)
        else:
            raise ConfigError(f"{key} = {value!r} is invalid: allowed is a list, e.g. 64,64")
        return tuple(_coerce_scalar(item, False, p, key) for p in parts)
    optional = type(None) in typing.get_args(hint)
    base = next((t for t in typing.get_args(hint) if t is not type(None)), hint)
    return _coerce_scalar(base, optional, value, key)


def _coerce_scalar(base: type, optional: bool, value: Any, key: str) -> Any:
    if isinstance(value, str):
        text = value.strip()
        if optional and text.lower() in ("none", "null", ""):
            return None
        if base is bool:
            lowered = text.lower()
            if lowered in ("true", "1", "yes", "on"):
                return True
            if lowered in ("false", "0", "no", "off"):
                return False
            raise ConfigError(f"{key} = {value!r} is invalid: allowed is true or false")
        if base in (int, float):
            try:
                number = float(text)
            except ValueError:
                raise ConfigError(f"{key} = {value!r} is invalid: allowed is a number") from None
            return int(number) if base is int and number.is_integer() else number
        return text
    if value is None and optional:
        return None
    if base is float and _is_concrete_number(value):
        return float(value)
    if base is int and _is_concrete_number(value) and float(value).is_integer():
        return int(value)
    if base is bool and isinstance(value, bool):
        return value
    allowed = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}[base]
    raise ConfigError(f"{key} = {value!r} is invalid: allowed is {allowed}")


def _paper() -> Config:
    return Config()


def _linear_griffin() -> Config:
    radio = RadioParams(xi_model="linear", on_object_penalty=1.0)
    return Config(radio=radio)


PRESETS: dict[str, typing.Callable[[], Config]] = {
    "paper": _paper,
    "linear-griffin": _linear_griffin,
}
"""Named configurations: 'paper' (default, xi = -1.5 dB) and 'linear-griffin' (xi = chi^2 M / Theta^2 linear)."""


def preset(name: str = "paper") -> Config:
    """The named preset's configuration; an unknown name raises :class:`ConfigError`."""
    if not isinstance(name, str):
        raise ConfigError(f"preset = {name!r} is invalid: allowed is one of {', '.join(map(repr, PRESETS))}")
    if name not in PRESETS:
        raise ConfigError(_unknown_message(name, list(PRESETS), "preset"))
    return PRESETS[name]()
