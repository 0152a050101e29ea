"""Sweeps: a tiny-budget reproduction through the local engine and Ray, skipping, failures, figures."""

import dataclasses
import json

import pytest
from click.testing import CliRunner

from mauav.cli import main
from mauav.experiments.paper import BUDGETS, experiment_jobs
from mauav.reports.stats import bootstrap_interval, iqm
from mauav.reports.timing import job_seconds
from mauav.runs.jobs import Job, result_path, run_local


def test_iqm_and_bootstrap():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 100]) == pytest.approx(4.5)  # middle half: 3, 4, 5, 6
    assert iqm([2.0, 4.0]) == 3.0
    lo, hi = bootstrap_interval([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    assert 1.0 <= lo < iqm([1, 2, 3, 4, 5, 6]) < hi <= 6.0


def test_jobs_are_keyed_by_their_resolved_config():
    a = experiment_jobs("trajectories", BUDGETS["tiny"])["K=20 L=200"]
    b = experiment_jobs("curves", BUDGETS["tiny"])["K=20 L=200"]
    assert [j.key() for j in a] == [j.key() for j in b]  # shared jobs run once
    k20 = experiment_jobs("vs-k", BUDGETS["tiny"])["K=20"]
    assert {j.key() for j in k20} == {j.key() for j in a}
    assert (
        len({j.key() for j in experiment_jobs("vs-k", BUDGETS["tiny"])["K=10"]} & {j.key() for j in a}) == 0
    )


def test_the_default_reproduction_trains_in_the_guided_setup():
    from mauav.experiments.reproduce import DEFAULT_SETUP

    assert DEFAULT_SETUP == "guided"
    jobs = experiment_jobs("trajectories", BUDGETS["tiny"], setup=DEFAULT_SETUP)["K=20 L=200"]
    learn = {(j.algo, j.antenna): j for j in jobs if j.kind == "learn"}
    assert all(
        j.scenario["mdp"]["action"] == "target" and j.scenario["mdp"]["observe_idle"] for j in learn.values()
    )
    assert learn["sac", "ma"].agent["prior_data"] == "planner" and "prior_data" not in learn["ac", "ma"].agent
    assert learn["sac", "ma"].agent["total_steps"] == BUDGETS["tiny"].steps["sac"]  # the budget decides
    # each label says what produced it: only SAC has the planner as teacher here
    assert learn["sac", "ma"].method.label == "SAC + MA (planner-guided)"
    assert learn["ac", "ma"].method.label == "AC + MA (guided MDP, no teacher)"
    paper = experiment_jobs("trajectories", BUDGETS["tiny"], setup="paper")["K=20 L=200"]
    assert {j.method.label for j in paper if j.kind == "learn"} == {
        "SAC + MA (paper setup)",
        "SAC + FPA (paper setup)",
        "AC + MA (paper setup)",
        "AC + FPA (paper setup)",
    }
    plans = [j for j in jobs if j.kind == "plan"]
    assert all(j.scenario["mdp"]["action"] == "polar" for j in plans)  # shared by both setups


# the sweep machinery in the paper setup: the guided runs' prior data is tested in test_main_job.py
SWEEP = ["reproduce", "trajectories", "--tiny", "--setup", "paper"]


@pytest.mark.slow  # 250 s on the 2-core machine: CI runs the plan-job sweep below through the same path
def test_tiny_sweep_local_then_ray_resume_and_figures(tmp_path):
    pytest.importorskip("ray", reason="the Ray engine's test needs Ray: pip install -e '.[dev]' or '.[ray]'")
    out = tmp_path / "rep"
    result = CliRunner().invoke(main, [*SWEEP, "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "6 job(s) run" in result.output and "0 failed" in result.output
    report = (out / "REPORT.md").read_text()
    assert "Fig. 5" in report
    assert (
        "Computed on " in report and "cores, jax " in report
    )  # where the jobs ran (docs/reproducing.md, "What the numbers depend on")
    assert (out / "figures" / "fig5_trajectories.png").is_file() and (
        out / "figures" / "fig5_trajectories.pdf"
    ).is_file()
    viewed = CliRunner().invoke(main, ["view", str(out)])
    assert viewed.exit_code == 0 and "6 mission(s)" in viewed.output, viewed.output
    assert (out / "mission.html").read_text().count('<path class="path" data-method=') == 6
    # a rerun skips every finished job
    again = CliRunner().invoke(main, [*SWEEP, "--out", str(out), "--quiet"])
    assert "0 job(s) run" in again.output
    # drop a result (an interrupted sweep) and let Ray (a local instance) finish it
    manifest = json.loads((out / "manifest.json").read_text())
    jobs = [Job(**j) for j in manifest["experiments"]["trajectories"]["K=20 L=200"]]
    result_path(out, jobs[-1]).unlink()  # a planner's (a Ray worker then needs no training compile)
    # a partial sweep says so in every output built from it (it used to look whole)
    partial = CliRunner().invoke(main, ["figures", "--from", str(out)])
    assert partial.exit_code == 0, partial.output
    assert "partial results: 1 job(s) have no result yet" in (out / "REPORT.md").read_text()
    assert json.loads((out / "summary.json").read_text())["missing_jobs"] == [jobs[-1].label()]
    viewed = CliRunner().invoke(main, ["view", str(out)])
    assert viewed.exit_code == 0 and "warning: partial results" in viewed.output, viewed.output
    assert '<p class="warning">partial results: 1 job(s)' in (out / "mission.html").read_text()
    ray_run = CliRunner().invoke(main, [*SWEEP, "--out", str(out), "--quiet", "--engine", "ray"])
    assert ray_run.exit_code == 0, ray_run.output
    assert "1 job(s) run" in ray_run.output and "0 failed" in ray_run.output
    assert all(result_path(out, j).is_file() for j in jobs)
    # figures are redrawn from data alone
    (out / "REPORT.md").unlink()
    redraw = CliRunner().invoke(main, ["figures", "--from", str(out)])
    assert redraw.exit_code == 0 and (out / "REPORT.md").is_file()
    # where the time went: every job timed whole, each once, by the label the report shows
    walls = {j.method.label: json.loads(result_path(out, j).read_text())["job_wall_s"] for j in jobs}
    timing = json.loads((out / "summary.json").read_text())["time"]
    assert timing["total_s"] == pytest.approx(sum(walls.values()))
    assert {label: m["seconds"] for label, m in timing["methods"].items()} == {
        k: [v] for k, v in walls.items()
    }
    assert all(m["partial"] == 0 for m in timing["methods"].values())
    report = (out / "REPORT.md").read_text()
    assert "## Where the time went" in report and all(f"| {label} | 1 |" in report for label in walls)


def test_a_sweep_runs_resumes_reports_views_and_finishes(tmp_path, monkeypatch):
    """The sweep machinery end to end at CI's budget: ``mauav reproduce`` with the trajectories
    experiment's plan jobs only (the nearest-neighbour planner: no training compile), through the local
    engine, a rerun, a partial report, the viewer and a rerun finishing a dropped job. Ray finishing one is
    the slow twin above (the tiny sweep with its learners): starting Ray took 100-300 s of CI's 2 loaded
    cores."""
    import mauav.experiments.reproduce as reproduce_module

    base = experiment_jobs("trajectories", BUDGETS["tiny"], setup="paper")["K=20 L=200"]
    plans = [dataclasses.replace(j, planner="nearest") for j in base if j.kind == "plan"]
    assert len(plans) == 2
    monkeypatch.setattr(reproduce_module, "experiment_jobs", lambda *args, **kwargs: {"K=20 L=200": plans})
    out = tmp_path / "rep"
    result = CliRunner().invoke(main, [*SWEEP, "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "2 job(s) run" in result.output and "0 failed" in result.output
    report = (out / "REPORT.md").read_text()
    assert "Fig. 5" in report and (out / "figures" / "fig5_trajectories.png").is_file()
    assert (
        "Computed on " in report and "cores, jax " in report
    )  # where the jobs ran (docs/reproducing.md, "What the numbers depend on")
    again = CliRunner().invoke(main, [*SWEEP, "--out", str(out), "--quiet"])
    assert "0 job(s) run" in again.output
    result_path(out, plans[-1]).unlink()
    partial = CliRunner().invoke(main, ["figures", "--from", str(out)])
    assert partial.exit_code == 0, partial.output
    assert "partial results: 1 job(s) have no result yet" in (out / "REPORT.md").read_text()
    viewed = CliRunner().invoke(main, ["view", str(out)])
    assert viewed.exit_code == 0 and "warning: partial results" in viewed.output, viewed.output
    rerun = CliRunner().invoke(main, [*SWEEP, "--out", str(out), "--quiet"])
    assert rerun.exit_code == 0, rerun.output
    assert "1 job(s) run" in rerun.output and "0 failed" in rerun.output
    assert all(result_path(out, j).is_file() for j in plans)
    viewed = CliRunner().invoke(main, ["view", str(out)])
    assert viewed.exit_code == 0 and "2 mission(s)" in viewed.output, viewed.output
    assert "partial results" not in (out / "REPORT.md").read_text()


def test_the_time_table_counts_older_results_by_their_training_or_planning_time():
    assert job_seconds({"job_wall_s": 12.5, "wall_s": 10.0}) == (12.5, True)
    assert job_seconds({"wall_s": 10.0}) == (10.0, False)  # a learn job written before 0.5.1
    assert job_seconds({"planning_time_s": 3.0}) == (3.0, False)  # a plan job written before 0.5.1


def test_a_failed_job_is_reported_and_does_not_stop_the_others(tmp_path):
    planner_job = experiment_jobs("trajectories", BUDGETS["tiny"])["K=20 L=200"][-1]
    good = dataclasses.replace(planner_job, planner="nearest")  # a plan job with no search to wait for
    bad = dataclasses.replace(good, antenna="laser")
    outcomes = {o["key"]: o for o in run_local([bad, good], tmp_path, workers=2)}
    assert outcomes[good.key()]["ok"] and result_path(tmp_path, good).is_file()
    assert not outcomes[bad.key()]["ok"] and "laser" in outcomes[bad.key()]["error"]
    assert (tmp_path / "jobs" / bad.key() / "error.txt").is_file()


def test_figures_before_any_job_finished_writes_a_partial_report(tmp_path):
    """``figures --from`` right after ``reproduce`` wrote its manifest (no job done) was a ZeroDivisionError."""
    jobs = experiment_jobs("trajectories", BUDGETS["tiny"], setup="paper")
    manifest = {
        "mauav_version": "test",
        "budget": dataclasses.asdict(BUDGETS["tiny"]),
        "setup": "paper",
        "fig5_layout": 0,
        "experiments": {"trajectories": {p: [dataclasses.asdict(j) for j in js] for p, js in jobs.items()}},
        "failures": [],
    }
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    result = CliRunner().invoke(main, ["figures", "--from", str(tmp_path)])
    assert result.exit_code == 0, result.output
    report = (tmp_path / "REPORT.md").read_text()
    assert "partial results: 6 job(s) have no result yet" in report and "Fig. 5" not in report


def test_figures_from_a_missing_directory_is_one_line(tmp_path):
    result = CliRunner().invoke(main, ["figures", "--from", str(tmp_path / "none")])
    assert result.exit_code != 0 and "no manifest.json" in result.output
