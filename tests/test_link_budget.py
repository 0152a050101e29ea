"""Coverage radii and the link-budget command."""

import json

import pytest
from click.testing import CliRunner

from mauav.cli import main
from mauav.config import preset
from mauav.physics.link import coverage_radius_m, link_budget


@pytest.mark.parametrize(
    ("preset_name", "antenna", "radius"),
    [("paper", "ma", 36.06), ("paper", "fpa", 7.17), ("linear-griffin", "ma", 18.54)],
)
def test_coverage_radius(preset_name, antenna, radius):
    r, binding, contiguous = coverage_radius_m(preset(preset_name), antenna)
    assert r == pytest.approx(radius, abs=0.01)
    assert binding == "C4"  # the round trip |h|^4 always binds before the BD's -50 dBm
    assert contiguous


def test_fpa_reads_nothing_under_linear_griffin():
    lb = link_budget(preset("linear-griffin"), "fpa")
    assert lb.coverage_radius_m is None
    assert not any(lb.readable.values())


def test_cli_table_says_plainly_when_nothing_is_readable():
    result = CliRunner().invoke(main, ["link-budget", "--preset", "linear-griffin"])
    assert result.exit_code == 0, result.output
    assert "reads nothing" in result.output
    assert "18.54 (C4 binds)" in result.output


def test_cli_json_has_the_same_numbers():
    result = CliRunner().invoke(main, ["link-budget", "--json", "--antenna", "ma"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    ma = data["antennas"]["ma"]
    assert ma["coverage_radius_m"] == pytest.approx(36.06, abs=0.01)
    assert ma["hover_power_w"] == pytest.approx(56.30, abs=0.02)
    assert ma["cruise_power_w"] == pytest.approx(40.60, abs=0.02)
    assert set(ma["rates_bps"]) == {"0", "10", "20", "30", "40", "50"}
    assert "fpa" not in data["antennas"]


def test_cli_override_changes_the_result():
    result = CliRunner().invoke(main, ["link-budget", "--json", "--set", "radio.gain_ma_dbi=13"])
    assert json.loads(result.output)["antennas"]["ma"]["coverage_radius_m"] > 40


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "scenario.sid_m=3"], "did you mean 'scenario.side_m'"),
        (["--set", "radio.bandwidth_hz=0"], "radio.bandwidth_hz = 0.0 is invalid"),
        (["--config", "no/such/file.toml"], "does not exist"),
    ],
)
def test_cli_bad_input_is_one_line(args, needle):
    result = CliRunner().invoke(main, ["link-budget", *args])
    assert result.exit_code != 0
    assert needle in result.output
    assert "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1
