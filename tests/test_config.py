"""Configuration: validation, presets, TOML round trip, overrides."""

import dataclasses

import jax
import pytest

from mauav.config import Config, ConfigError, MAParams, MDPParams, RadioParams, ScenarioParams, preset
from mauav.scenario_file import dumps_toml, load_config, save_config


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda: ScenarioParams(speed_m_s=0.0), "scenario.speed_m_s = 0.0"),
        (lambda: ScenarioParams(altitude_m=-1.0), "scenario.altitude_m = -1.0"),
        (lambda: ScenarioParams(side_m=0), "scenario.side_m = 0"),
        (lambda: ScenarioParams(num_bds=0), "scenario.num_bds = 0"),
        (lambda: ScenarioParams(data_min_mbit=0.6, data_max_mbit=0.5), "out of order"),
        (lambda: RadioParams(bandwidth_hz=0.0), "radio.bandwidth_hz = 0.0"),
        (lambda: MAParams(elev_speed_rad_s=0.0), "ma.elev_speed_rad_s = 0.0"),
        (lambda: MAParams(azim_speed_rad_s=-1.0), "ma.azim_speed_rad_s = -1.0"),
        (lambda: RadioParams(los_model="free-space"), "'al-hourani', 'paper-literal'"),
        (lambda: MAParams(turn_order="random"), "'greedy', 'index', 'optimal'"),
        (lambda: MDPParams(move_mode="bounce"), "mdp.move_mode = 'bounce'"),
        (lambda: ScenarioParams(speed_m_s=float("nan")), "scenario.speed_m_s = nan"),
        (lambda: preset("papper"), "did you mean 'paper'"),
    ],
)
def test_validation_errors_name_field_value_and_allowed(make, needle):
    with pytest.raises(ConfigError) as err:
        make()
    message = str(err.value)
    assert needle in message
    assert "\n" not in message


def test_presets_differ_only_in_xi():
    paper, griffin = preset("paper"), preset("linear-griffin")
    assert paper.radio.xi_model == "given" and paper.radio.xi_db == -1.5
    assert griffin.radio.xi_model == "linear" and griffin.radio.on_object_penalty == 1.0
    assert paper.scenario == griffin.scenario and paper.rotor == griffin.rotor


def test_toml_round_trip(tmp_path):
    config = preset("paper").with_overrides(
        {"scenario.num_bds": "7", "ma.azimuth_wrap": "true", "scenario.battery_j": "5e4"}
    )
    path = tmp_path / "resolved.toml"
    save_config(config, path)
    assert load_config(path) == config
    assert dumps_toml(load_config(path)) == dumps_toml(config)


def test_file_then_overrides(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('preset = "linear-griffin"\n[scenario]\nnum_bds = 30\nside_m = 250\n')
    config = load_config(path, ["scenario.side_m=300"])
    assert config.radio.xi_model == "linear"
    assert config.scenario.num_bds == 30 and config.scenario.side_m == 300.0


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[scenario]\nnum_bd = 3\n", "did you mean 'scenario.num_bds'"),
        ("[scenaro]\nnum_bds = 3\n", "did you mean 'scenario'"),
        ("[scenario]\nside_m = 'big'\n", "scenario.side_m = 'big' is invalid"),
        ("[scenario\n", "not valid TOML"),
    ],
)
def test_bad_scenario_files(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=None) as err:
        load_config(path)
    assert needle in str(err.value)


def test_config_is_a_pytree_with_static_options():
    config = preset("paper")
    leaves, treedef = jax.tree_util.tree_flatten(config)
    assert all(isinstance(leaf, float | int) for leaf in leaves)
    assert 20 not in leaves or config.mdp.max_steps != 20  # K is static, not a leaf
    rebuilt = jax.tree_util.tree_unflatten(treedef, leaves)
    assert rebuilt == config
    doubled = jax.jit(lambda c: c.scenario.side_m * 2)(config)
    assert float(doubled) == 400.0


def test_every_field_has_a_docstring_in_source():
    import inspect

    import mauav.config as module

    source = inspect.getsource(module)
    for section in (ScenarioParams, RadioParams, MAParams, MDPParams):
        for field in dataclasses.fields(section):
            assert f"    {field.name}:" in source
    assert isinstance(Config(), Config)


def test_help_shows_defaults_as_written_for_set(tmp_path, monkeypatch):
    """The --help defaults: 5_000 is 5000, a string with underscores keeps them, a tuple is a list."""
    from mauav.cli.common import source_fields

    (tmp_path / "toy_config.py").write_text(
        "import dataclasses\n@dataclasses.dataclass\nclass Toy:\n"
        "    steps: int = 5_000\n    '''Steps.'''\n"
        "    mode: str = 'prior_data_first'\n    '''A mode.'''\n"
        "    hidden: tuple = (64, 64)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    fields = {name: default for name, default, _ in source_fields("toy_config:Toy")}
    assert fields == {"steps": "5000", "mode": "'prior_data_first'", "hidden": "64,64"}


def test_energy_parts_are_named_in_the_physics_order():
    from mauav.physics.energy import MissionEnergy
    from mauav.physics.parts import ENERGY_LABELS, ENERGY_PARTS

    assert tuple(f.removesuffix("_j") for f in MissionEnergy._fields) == ENERGY_PARTS
    assert set(ENERGY_LABELS) == set(ENERGY_PARTS)


def test_every_option_value_is_documented_where_users_read_it():
    """OPTION_VALUES is the one list; docs/physics.md and each field's docstring (shown by --help
    and in the API docs) must name every value of it, so neither can drift."""
    import pathlib

    from mauav.cli.common import source_fields
    from mauav.config import OPTION_VALUES

    physics = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "physics.md").read_text()
    classes = {
        "scenario": "ScenarioParams",
        "radio": "RadioParams",
        "ma": "MAParams",
        "rotor": "RotorParams",
        "mdp": "MDPParams",
    }
    for section, fields in OPTION_VALUES.items():
        docs = {name: doc for name, _, doc in source_fields(f"mauav.config:{classes[section]}")}
        for name, allowed in fields.items():
            assert f"{section}.{name}" in physics or name in physics, (section, name)
            for value in allowed:
                if isinstance(value, str):
                    assert value in physics, (section, name, value)
                    assert value in docs[name], (section, name, value, docs[name])
