"""Antenna models: the registry, and a third, toy antenna added in this one file.

The toy shows what adding an antenna takes: one subclass of AntennaModel and
one register_antenna call. The environment, the link budget, the planner and
the lower bound then work with it unchanged.
"""

import dataclasses
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import hand_episodes as hand
from mauav.env import layout_from_seed, make_env
from mauav.env.rollout import rollout_actions
from mauav.physics.antennas import (
    ANTENNAS,
    AntennaModel,
    MovableAntenna,
    get_antenna,
    register_antenna,
    unregister_antenna,
)
from mauav.physics.link import link_budget
from mauav.physics.turn_order import serve
from mauav.planners import PlannerOptions, lower_bound, plan_actions, plan_mission


@dataclasses.dataclass(frozen=True)
class InstantTurnAntenna(AntennaModel):
    """Toy: a steerable antenna 2 dB better than the MA whose turns take no time or energy."""

    name: ClassVar[str] = "instant"
    label: ClassVar[str] = "INSTANT"
    description: ClassVar[str] = "toy: directional, turns instantly"
    pointing_dims: ClassVar[int] = 2
    extra_gain_db: float = 2.0

    def gain_dbi(self, config):
        return config.radio.gain_ma_dbi + self.extra_gain_db

    def pointing(self, unit):
        return 0.5 * jnp.pi * unit[0], 2.0 * jnp.pi * unit[1]

    def reorient(self, theta, phi, served, theta0, phi0, config):
        sequence = serve(theta, phi, served, theta0, phi0, config.ma)[0]
        zero = jnp.zeros((), jnp.float32)
        return sequence, zero, zero


@pytest.fixture
def toy():
    model = register_antenna(InstantTurnAntenna())
    yield model
    unregister_antenna(model.name)


def test_registry_holds_the_paper_antennas():
    assert list(ANTENNAS)[:2] == ["ma", "fpa"]
    assert get_antenna("ma") == MovableAntenna() and get_antenna(get_antenna("fpa")) is ANTENNAS["fpa"]
    assert get_antenna("ma").action_dim == 4 and get_antenna("fpa").action_dim == 2
    assert get_antenna("ma").steerable and not get_antenna("fpa").steerable
    with pytest.raises(ValueError, match="antenna = 'yagi' is invalid: allowed is 'ma', 'fpa'"):
        get_antenna("yagi")
    with pytest.raises(ValueError, match="already registered"):

        @dataclasses.dataclass(frozen=True)
        class Impostor(AntennaModel):
            name: ClassVar[str] = "ma"
            label: ClassVar[str] = "MA2"
            description: ClassVar[str] = ""

        register_antenna(Impostor())


def test_a_toy_antenna_runs_through_env_link_budget_planner_and_bound(toy):
    config = hand.config().with_overrides({"scenario.num_bds": 6})
    layout = layout_from_seed(4, config.scenario)
    assert link_budget(config, "instant").gain_dbi == pytest.approx(12.0)
    assert link_budget(config, "instant").coverage_radius_m > link_budget(config, "ma").coverage_radius_m
    env, params = make_env(config, "instant", layout)
    assert env.antenna is toy and env.action_dim == 4 and env.name == "MAUAV-INSTANT"
    plan = plan_mission(config, layout, "instant", PlannerOptions(time_limit_s=0.3))
    _, summary = rollout_actions(
        env, params, plan_actions(config, layout, "instant", plan), jax.random.key(0)
    )
    assert summary.all_read and summary.ma_time_s == 0.0 and summary.energy_j["ma"] == 0.0
    bound = lower_bound(config, layout, "instant", time_limit_s=0.3, upper_m=summary.distance_m)
    assert bound.mission_time_s <= summary.mission_time_s + 1e-6
    # a wider readable disc can only shorten the shortest close-enough tour
    assert bound.distance_m <= lower_bound(config, layout, "ma", time_limit_s=0.3).distance_m + 1e-6
    _, state = env.reset(jax.random.key(1), params)
    _obs, state, reward, _done, info = env.step_env(jax.random.key(2), state, np.zeros(4, np.float32), params)
    assert np.isfinite(float(reward)) and float(info["ma_time_s"]) == 0.0


def test_every_antenna_has_a_gymnasium_id(toy):
    import gymnasium

    import mauav

    assert set(mauav.BUILTIN_GYM_IDS) <= set(ANTENNAS)
    for name in ANTENNAS:
        env_id = mauav.BUILTIN_GYM_IDS.get(name, f"mauav/MAUAV-{ANTENNAS[name].label}-v0")
        assert env_id in gymnasium.registry
    assert "mauav/MAUAV-INSTANT-v0" in gymnasium.registry
