"""The planning registry (``mauav.planning``): every method behind one interface, and a toy planner added in
this one file (one class and one ``register_planner`` call), planned from the command line."""

import dataclasses
import json

import numpy as np
import pytest
from click.testing import CliRunner

from mauav.cli.main import main
from mauav.config import Config, ConfigError
from mauav.env import layout_from_seed
from mauav.planners.base import PlannerOptions, PlanResult, flown_plan, hover_actions
from mauav.planning import METHODS, PlanningMethod, get_method, register_planner, unregister_planner


@dataclasses.dataclass(frozen=True)
class ToyOptions:
    offset_m: float = 0.0


class OverEveryBD:
    """Toy: hover over each BD in file order (no search)."""

    options_class = ToyOptions
    title = "toy"

    def plan(self, config, layout, antenna, options):
        hover = np.asarray(layout.bd_xy_m, np.float64) + options.offset_m
        zeros = np.zeros(len(hover))
        plan = PlanResult(hover, zeros, zeros, 0.0, 0.0, "toy")
        return flown_plan(config, layout, antenna, plan, self.label(antenna, options))

    def plan_batch(self, config, layouts, antenna, options):
        return [self.plan(config, layout, antenna, options) for layout in layouts]

    def unavailable(self, antenna, options):
        return None if antenna == "ma" else "the toy planner flies the MA only"

    def label(self, antenna, options):
        return f"toy + {antenna}"


@pytest.fixture
def toy():
    method = register_planner(PlanningMethod("toy", "tests:unused", ("offset_m",), "toy"), OverEveryBD())
    yield method
    unregister_planner("toy")


def test_every_method_names_its_options_fields():
    """The light registry's option names are the options dataclass's fields (checked before JAX loads)."""
    assert set(METHODS) >= {"cetsp", "cover", "nearest", "policy"}
    for method in METHODS.values():
        fields = tuple(f.name for f in dataclasses.fields(method.planner.options_class))
        assert method.option_names == fields, method.name
    with pytest.raises(ConfigError, match="method = 'cetps' is invalid \\(did you mean 'cetsp'\\?\\)"):
        get_method("cetps")
    with pytest.raises(ConfigError, match="samples is not an option of method 'cetsp'"):
        get_method("cetsp").make_options({"samples": 4})


def test_a_toy_planner_is_one_class_and_one_registration(toy, tmp_path):
    out = tmp_path / "plan.json"
    result = CliRunner().invoke(
        main,
        [
            "plan",
            "--layout-seed",
            "3",
            "--method",
            "toy",
            "--bound-time",
            "0",
            "--save-plan",
            str(out),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["label"] == "toy + ma" and report["finished"]
    assert report["summary"]["steps"] <= 20  # the episode ends once every BD is read
    assert len(json.loads(out.read_text())["steps"]) == 20
    refused = CliRunner().invoke(main, ["plan", "--layout-seed", "3", "--method", "toy", "--antenna", "fpa"])
    assert refused.exit_code != 0 and "the toy planner flies the MA only" in refused.output
    assert "Traceback" not in refused.output


def test_an_option_the_method_lacks_is_refused_before_any_work():
    result = CliRunner().invoke(main, ["plan", "--layout-seed", "3", "--samples", "4"])
    assert result.exit_code != 0 and "--samples is not an option of method 'cetsp'" in result.output
    result = CliRunner().invoke(
        main, ["plan", "--layout-seed", "3", "--method", "policy", "--max-rounds", "3"]
    )
    assert result.exit_code != 0 and "--max-rounds is not an option of method 'policy'" in result.output


def test_a_plan_is_flown_once_with_the_actions_a_plan_file_gives():
    """A planner's result carries its flight: the closed-form actions are the ones simulate resolves from
    the saved plan's steps, and the summary is the env's."""
    from mauav.env import make_env
    from mauav.env.plan import plan_to_actions

    config = Config()
    layout = layout_from_seed(5, config.scenario)
    method = get_method("nearest")
    plan = method.planner.plan(config, layout, "ma", method.make_options())
    env, params = make_env(config, "ma", layout)
    np.testing.assert_array_equal(plan.actions, plan_to_actions(env, params, plan.steps()))
    np.testing.assert_array_equal(
        plan.actions, hover_actions(config, plan.hover_xy_m, plan.theta_init, plan.phi_init)
    )
    assert plan.summary.all_read and plan.summary.hover_points == len(plan.hover_xy_m)
    assert plan.label == "nearest neighbour + MA"


def test_the_planner_repeats_under_a_work_bound(monkeypatch):
    """The default planner is bounded by work: a clock racing ahead (a loaded machine) gives the same plan."""
    config = Config()
    layout = layout_from_seed(2, config.scenario)
    options = PlannerOptions(max_rounds=4)
    assert options.bounded_by_work and options.describe(20) == "4 rounds"
    first = get_method("cetsp").planner.plan(config, layout, "ma", options)
    clock = [0.0]

    def racing():
        clock[0] += 30.0
        return clock[0]

    monkeypatch.setattr("mauav.planners.search.time.perf_counter", racing)
    monkeypatch.setattr("mauav.planners.mission.time.perf_counter", racing)
    again = get_method("cetsp").planner.plan(config, layout, "ma", options)
    np.testing.assert_array_equal(again.hover_xy_m, first.hover_xy_m)
    assert again.summary.mission_time_s == first.summary.mission_time_s


def test_many_layouts_in_one_call_write_a_row_each_and_resume(tmp_path):
    out = tmp_path / "rows.jsonl"
    args = [
        "plan",
        "--method",
        "nearest",
        "--layout-seeds",
        "0:3",
        "--out",
        str(out),
        "--workers",
        "1",
        "--json",
    ]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["layout"] for r in rows] == ["seed:0", "seed:1", "seed:2"]
    assert all(r["all_read"] and r["method"] == "nearest neighbour + MA" for r in rows)
    summary = json.loads(result.output)
    assert summary["layouts"] == 3 and summary["all_read"] == 3
    assert json.loads((tmp_path / "rows.summary.json").read_text())["layouts"] == 3
    # an interrupted batch: two rows kept in the partial file, the third planned again, the same rows
    partial = tmp_path / "again.jsonl.partial"
    partial.write_text("".join(json.dumps(r) + "\n" for r in rows[:2]) + '{"layout": "seed:2", "mis')
    again = CliRunner().invoke(main, [*args[:-5], "--out", str(tmp_path / "again.jsonl"), "--workers", "1"])
    assert again.exit_code == 0, again.output
    redone = [json.loads(line) for line in (tmp_path / "again.jsonl").read_text().splitlines()]
    assert redone[:2] == rows[:2] and not partial.exists()  # the kept rows, as they were
    assert {**redone[2], "planning_time_s": 0} == {
        **rows[2],
        "planning_time_s": 0,
    }  # the third, planned again


def test_many_layouts_refuse_one_layout_options(tmp_path):
    result = CliRunner().invoke(main, ["plan", "--layout-seeds", "0:3"])
    assert result.exit_code != 0 and "give --out FILE.jsonl" in result.output
    result = CliRunner().invoke(main, ["plan", "--layout-seeds", "3:1", "--out", str(tmp_path / "r.jsonl")])
    assert result.exit_code != 0 and "--layout-seeds '3:1' is invalid" in result.output
    result = CliRunner().invoke(main, ["plan", "--layout-seed", "1", "--out", str(tmp_path / "r.jsonl")])
    assert result.exit_code != 0 and "--out and --workers are for many layouts" in result.output


def test_the_main_job_leaves_out_a_policy_without_weights():
    """An antenna the package ships no weights for gets no policy job (``mauav run`` says so)."""
    from mauav.experiments.main_job import main_jobs, policy_unavailable
    from mauav.physics.antennas import register_antenna, unregister_antenna
    from test_antennas import InstantTurnAntenna

    model = register_antenna(InstantTurnAntenna())
    try:
        jobs = main_jobs(Config())
        assert "no shipped weights for the INSTANT" in policy_unavailable("instant")
        assert {j.antenna for j in jobs if j.planner == "policy"} == {"ma", "fpa"}
        assert any(j.antenna == "instant" and j.kind == "plan" and j.planner is None for j in jobs)
    finally:
        unregister_antenna(model.name)


def test_each_methods_label_title_is_its_planners_and_needs_no_import():
    """A report labels plan jobs from the registry alone (no JAX for a label); the title written there is
    the planner object's own."""
    import subprocess
    import sys

    from mauav.planning import METHODS

    for method in METHODS.values():
        assert method.title == method.planner.title, method.name
    script = (
        "import sys\nfrom mauav.runs.jobs import Method\n"
        "print(Method('plan', 'ma', planner='policy').label, 'jax' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "generalist policy + MA False", done.stderr[-1500:]
