"""Antenna models: one object per kind of UAV antenna, and the registry they are found in.

An antenna model says everything the rest of the package needs to know
about an antenna:

- its gain G_TR [dBi] under a configuration (paper eq. (4), Table I);
- whether it points (``steerable``), and so whether the action carries the
  initial pointing (theta_init, phi_init) of the paper's action (17);
- how the extra action dimensions map to physical units;
- its reorientation model at a hover point: the order in which it serves the
  readable BDs, the time [s] and the energy [J] of its turns (eqs. (13)-(14)).

The environment, the planners, the link budget and the command line read the
model from :data:`ANTENNAS`; adding an antenna is one module that subclasses
:class:`AntennaModel` and calls :func:`register_antenna`. Models are frozen
and hashable, so they can be static arguments of ``jax.jit``.
"""

import dataclasses
import math
from typing import TYPE_CHECKING, Any, ClassVar

from mauav.config import Config

if TYPE_CHECKING:
    import jax

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
STRAIGHT_DOWN_RAD = 1e-6
"""An initial elevation within this of pi/2 points straight down: its azimuth is undefined."""


@dataclasses.dataclass(frozen=True)
class AntennaModel:
    """The interface of an antenna (see the module docstring); subclasses set the class fields."""

    name: ClassVar[str]
    """Registry key, used on the command line and in files (e.g. ``"ma"``)."""
    label: ClassVar[str]
    """Short display name (e.g. ``"MA"``)."""
    description: ClassVar[str]
    """One line for ``--help``."""
    pointing_dims: ClassVar[int] = 0
    """Action dimensions beyond (a_f, a_r) that set the initial pointing."""

    @property
    def steerable(self) -> bool:
        """True when the antenna turns to each BD (and so has a pointing action)."""
        return self.pointing_dims > 0

    @property
    def action_dim(self) -> int:
        """Dimension of the agent's action: a_f, a_r and the pointing dimensions."""
        return 2 + self.pointing_dims

    def gain_dbi(self, config: Config) -> Any:
        """G_TR [dBi] under ``config``."""
        raise NotImplementedError

    def pointing(self, unit: "jax.Array") -> "tuple[jax.Array, jax.Array]":
        """(theta_init [rad], phi_init [rad]) from the pointing dimensions, each mapped to [0, 1]."""
        import jax.numpy as jnp

        zero = jnp.zeros((), jnp.float32)
        return zero, zero

    def unit_pointing(self, theta_init: "jax.Array", phi_init: "jax.Array") -> "jax.Array":
        """The pointing dimensions in [0, 1] [pointing_dims] of (theta_init, phi_init): :meth:`pointing` inverted.

        Needed to turn a plan into agent actions (a steerable model must define it).
        """
        import jax.numpy as jnp

        if self.steerable:
            raise NotImplementedError(f"the {self.label} antenna model does not define unit_pointing")
        return jnp.zeros((self.pointing_dims,), jnp.float32)

    def reorient(
        self,
        theta: "jax.Array",
        phi: "jax.Array",
        served: "jax.Array",
        theta0: "jax.Array",
        phi0: "jax.Array",
        config: Config,
    ) -> "tuple[jax.Array, jax.Array, jax.Array]":
        """Serve the BDs ``served`` [K] (elevations ``theta``, azimuths ``phi`` [rad]) from (theta0, phi0).

        Returns the [K] serving sequence (-1 padded), the turning time [s] and energy [J].
        A fixed antenna does not turn: no sequence, zero time and energy.
        """
        import jax.numpy as jnp

        k = served.shape[0]
        zero = jnp.zeros((), jnp.float32)
        return -jnp.ones(k, jnp.int32), zero, zero

    def sequence_time_s(
        self,
        theta: "jax.Array",
        phi: "jax.Array",
        sequence: "jax.Array",
        theta0: "jax.Array",
        phi0: "jax.Array",
        config: Config,
    ) -> "jax.Array":
        """The turning time [s] of serving ``sequence`` ([K], -1 padded, as :meth:`reorient` returns it) from
        (theta0, phi0): the same time, computed along a given order, so it is differentiable in the angles
        (the order itself is not). A fixed antenna: zero."""
        import jax.numpy as jnp

        return jnp.zeros((), jnp.float32)


@dataclasses.dataclass(frozen=True)
class MovableAntenna(AntennaModel):
    """The paper's directional movable antenna: gain ``radio.gain_ma_dbi``, turns by ``[ma]``."""

    name: ClassVar[str] = "ma"
    label: ClassVar[str] = "MA"
    description: ClassVar[str] = "directional movable antenna (turns to each BD)"
    pointing_dims: ClassVar[int] = 2

    def gain_dbi(self, config: Config) -> Any:
        return config.radio.gain_ma_dbi

    def pointing(self, unit: "jax.Array") -> "tuple[jax.Array, jax.Array]":
        """theta_init = (pi/2) u_0 in [0, pi/2], phi_init = 2 pi u_1 in [0, 2 pi] (action (17))."""
        return HALF_PI * unit[0], TWO_PI * unit[1]

    def unit_pointing(self, theta_init, phi_init):
        import jax.numpy as jnp

        theta = jnp.clip(jnp.asarray(theta_init, jnp.float32), 0.0, HALF_PI)
        return jnp.stack([theta / HALF_PI, jnp.mod(jnp.asarray(phi_init, jnp.float32), TWO_PI) / TWO_PI])

    def reorient(self, theta, phi, served, theta0, phi0, config):
        """The configured serving order (docs/physics.md reading 6), eqs. (13)-(14).

        A pointing straight down (theta_init = pi/2) has no azimuth: the first turn
        costs no azimuth change; a BD whose ``phi`` is NaN (directly below) neither.
        """
        from mauav.physics.turn_order import serve

        return serve(theta, phi, served, *self._start(theta0, phi0), config.ma)

    def sequence_time_s(self, theta, phi, sequence, theta0, phi0, config):
        from mauav.physics.turn_order import sequence_cost

        return sequence_cost(sequence, theta, phi, *self._start(theta0, phi0), config.ma)[0]

    @staticmethod
    def _start(theta0, phi0):
        """The initial pointing as the turns start from it: theta in [0, pi/2], no azimuth straight down."""
        import jax.numpy as jnp

        theta0 = jnp.clip(theta0, 0.0, HALF_PI)
        return theta0, jnp.where(theta0 >= HALF_PI - STRAIGHT_DOWN_RAD, jnp.nan, jnp.mod(phi0, TWO_PI))


@dataclasses.dataclass(frozen=True)
class FixedOmniAntenna(AntennaModel):
    """The fixed-position omni antenna baseline (FPA): gain ``radio.gain_fpa_dbi``, no turning."""

    name: ClassVar[str] = "fpa"
    label: ClassVar[str] = "FPA"
    description: ClassVar[str] = "fixed-position omni antenna (no turning)"

    def gain_dbi(self, config: Config) -> Any:
        return config.radio.gain_fpa_dbi


ANTENNAS: dict[str, AntennaModel] = {}
"""Registered antenna models by name (``"ma"``, ``"fpa"`` and whatever else is registered)."""

DEFAULT_ANTENNA = "ma"


def register_antenna(model: AntennaModel) -> AntennaModel:
    """Add ``model`` to :data:`ANTENNAS` under ``model.name`` (a name may not be taken twice)."""
    if not isinstance(model, AntennaModel):
        raise TypeError(f"{model!r} is not an AntennaModel")
    if model.name in ANTENNAS and ANTENNAS[model.name] != model:
        raise ValueError(f"an antenna named {model.name!r} is already registered")
    ANTENNAS[model.name] = model
    from mauav.registration import gym_id, register_gym_id

    register_gym_id(model.name, gym_id(model.name, model.label))
    return model


def unregister_antenna(name: str) -> None:
    """Remove a registered antenna (for tests and plug-ins)."""
    ANTENNAS.pop(name, None)


def get_antenna(antenna: "str | AntennaModel") -> AntennaModel:
    """The model of ``antenna`` (a registered name, or a model, returned as is)."""
    if isinstance(antenna, AntennaModel):
        return antenna
    if antenna not in ANTENNAS:
        allowed = ", ".join(repr(n) for n in ANTENNAS)
        raise ValueError(f"antenna = {antenna!r} is invalid: allowed is {allowed}")
    return ANTENNAS[antenna]


def antenna_names() -> tuple[str, ...]:
    """Names of the registered antennas, in registration order."""
    return tuple(ANTENNAS)


register_antenna(MovableAntenna())
register_antenna(FixedOmniAntenna())
