"""The ablation (docs/agents.md "Ablation"): its jobs, their labels, and its table from saved results."""

import re

import numpy as np
import pytest
from click.testing import CliRunner

from mauav.cli import main
from mauav.experiments.paper import ABLATION_LAYOUTS, ABLATION_SETUPS, BUDGETS, experiment_jobs
from mauav.fileio import write_json_atomic
from mauav.runs.jobs import result_path
from mauav.runs.spec import uses_teacher


def _jobs():
    return [job for jobs in experiment_jobs("ablation", BUDGETS["tiny"]).values() for job in jobs]


def test_each_learner_is_labelled_by_what_it_got_and_shares_the_headlines_jobs():
    jobs = _jobs()
    learned = [j for j in jobs if j.kind == "learn"]
    assert len(learned) == len(ABLATION_SETUPS) * 2 * len(ABLATION_LAYOUTS)
    assert {j.algo for j in learned} == {"sac"}
    labels = {j.method.label for j in learned}
    assert labels == {
        f"SAC + {a} ({what})"
        for a in ("MA", "FPA")
        for what in (
            "paper setup",
            "guided MDP, no teacher",
            "cloning the planner, no RL loss",
            "planner's mission as prior data, no cloning",
            "planner-guided",
        )
    }
    by_setup = {j.setup: j for j in learned if j.antenna == "ma" and j.layout_seed == 0}
    assert not uses_teacher(by_setup["guided-rl"].agent) and not uses_teacher(by_setup["paper"].agent)
    bc = by_setup["guided-bc"].agent
    assert (bc["prior_fraction"], bc["actor_rl_weight"], bc["bc_weight"]) == (0.0, 0.0, 1000.0)
    assert by_setup["guided-prior"].agent["bc_weight"] == 0.0
    # the same budget for every learner: a comparison between equals
    assert len({j.agent["total_steps"] for j in learned}) == 1
    # apart from the teacher, guided-rl's settings are guided's
    teacherless = ("prior_data", "bc_weight", "prior_margin_m", "prior_robust_m")
    strip = lambda a: {k: v for k, v in a.items() if k not in teacherless}  # noqa: E731
    assert strip(by_setup["guided-rl"].agent) == strip(by_setup["guided"].agent)
    assert by_setup["guided-rl"].scenario == by_setup["guided"].scenario
    # the paper and guided learners are the headline's own jobs, so one directory can hold both
    keys = {j.key() for j in learned}
    for setup in ("paper", "guided"):
        headline = experiment_jobs("headline", BUDGETS["tiny"], setup=setup)
        shared = {j.key() for pt in headline.values() for j in pt if j.kind == "learn" and j.algo == "sac"}
        assert len(shared & keys) == 2 * 2  # layouts 0 and 100 (tiny: one held-out layout), MA and FPA


def _evaluation(mission, all_read=True):
    return {"mission_time_s": mission, "all_read": all_read}


def test_the_table_shows_missions_read_counts_ratios_and_the_teacher(tmp_path):
    from mauav.reports.figures import draw_all

    jobs = _jobs()
    rng = np.random.default_rng(0)
    planned = {}
    for job in jobs:
        if job.kind == "plan":
            planned[(job.antenna, job.layout_seed)] = 40.0 + job.layout_seed / 10
            result = {"evaluations": [_evaluation(planned[(job.antenna, job.layout_seed)])]}
        else:
            result = {"evaluations": [_evaluation(50.0 + rng.random(), all_read=job.setup != "paper")]}
            result["wall_s"] = 100.0
            if job.setup == "guided":
                result["teacher"] = _evaluation(41.0)
        write_json_atomic(result_path(tmp_path, job), result)
    manifest = {
        "mauav_version": "test",
        "budget": {"name": "tiny", "steps": {"sac": 1500}, "seeds": 1, "held_out_layouts": 1},
        "setup": "guided",
        "experiments": {"ablation": experiment_jobs("ablation", BUDGETS["tiny"])},
    }
    write_json_atomic(tmp_path / "manifest.json", {k: _plain(v) for k, v in manifest.items()})
    report = draw_all(tmp_path).read_text()
    assert "**The ablation only**" in report and "## Ablation" in report
    paper = re.search(r"\| SAC \+ MA \(paper setup\) \|(.*)\|", report).group(1)
    assert paper.count("none read all (0/1)") == 3 and "| 0/3 |" in paper  # never hidden
    guided = [j for j in jobs if j.kind == "learn" and j.setup == "guided" and j.antenna == "ma"]
    ratios = [
        _result(tmp_path, j)["evaluations"][0]["mission_time_s"] / planned[("ma", j.layout_seed)]
        for j in guided
    ]
    row = re.search(r"\| SAC \+ MA \(planner-guided\) \|(.*)\|", report).group(1)
    assert f"| {np.mean(ratios):.3f} | 3/3 | 100 s" in row
    teacher = re.search(
        r"\| the teacher alone: the planner's robust mission \+ MA \(no learning\) \|(.*)\|", report
    )
    expected = np.mean([41.0 / planned[("ma", s)] for s in ABLATION_LAYOUTS])
    assert teacher.group(1).count("41.00 s") == 3 and f"{expected:.3f}" in teacher.group(1)


def _result(root, job):
    import json

    return json.loads(result_path(root, job).read_text())


def _plain(value):
    import dataclasses

    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    return value


def test_reproduce_names_the_ablation_and_refuses_unknown_experiments(tmp_path):
    result = CliRunner().invoke(main, ["reproduce", "nonsense", "--out", str(tmp_path)])
    assert result.exit_code != 0 and "ablation" in result.output
    from mauav.experiments.paper import EXPERIMENTS

    assert "ablation" not in EXPERIMENTS  # the default reproduction does not pay for it


@pytest.mark.slow  # the algorithm is checked in CI by test_guided's cloning test
@pytest.mark.parametrize("setup", ["guided-bc"])
def test_cloning_alone_trains_and_evaluates_from_the_cli(tmp_path, setup):
    out = tmp_path / setup
    args = [
        "train", "--setup", setup, "--out", str(out), "--steps", "400", "--log-interval", "400", "--quiet",
        "--set", "scenario.num_bds=3", "--set", "sac.num_envs=2", "--set", "sac.learning_starts=200",
        "--set", "sac.buffer_size=2000", "--set", "sac.batch_size=32", "--set", "sac.hidden=16,16",
    ]  # fmt: skip
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert (out / "prior.json").is_file()  # the guide comes from the planner's mission
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out)])
    assert result.exit_code == 0, result.output
    assert "cloning the planner, no RL loss" in result.output
