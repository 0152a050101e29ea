"""The main job, end to end at a tiny budget."""

import json
import re

import pytest
from click.testing import CliRunner

from mauav.cli import main

ALL_METHODS = {
    "SAC + MA (planner-guided)",
    "SAC + FPA (planner-guided)",
    "SAC + MA (paper setup)",
    "SAC + FPA (paper setup)",
    "planner + MA",
    "planner + FPA",
    "nearest neighbour + MA",
    "generalist policy + MA",
    "generalist policy + FPA",
}
CI_METHODS = {  # one job of each kind: guided learning, paper learning, planner, baseline, policy
    "SAC + MA (planner-guided)",
    "SAC + MA (paper setup)",
    "planner + MA",
    "nearest neighbour + MA",
    "generalist policy + MA",
}


@pytest.mark.slow  # every method (9 jobs); CI runs the twin below with one job of each kind
def test_main_job_reports_every_method_and_resumes(tmp_path):
    _check_main_job(tmp_path, ALL_METHODS)


def test_main_job_with_one_job_of_each_kind_reports_and_resumes(tmp_path, monkeypatch):
    """The same command and checks with the MA's jobs only (the FPA's are the same code with another
    antenna; the full set is the slow test above and ``benchmarks/main_job.py``)."""
    import mauav.experiments.main_job as main_job

    every = main_job.main_jobs

    def fewer(*args, **kwargs):
        return [j for j in every(*args, **kwargs) if j.method.label in CI_METHODS]

    monkeypatch.setattr(main_job, "main_jobs", fewer)
    _check_main_job(tmp_path, CI_METHODS)


def _check_main_job(tmp_path, expected):
    out = tmp_path / "main"
    args = ["run", "--sac-steps", "1000", "--out", str(out), "--quiet", "--set", "scenario.num_bds=8"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    results = json.loads((out / "results.json").read_text())
    assert set(results["methods"]) == expected
    assert results["methods"]["planner + MA"]["all_read"]
    for name in ("REPORT.md", "trajectories.png", "trajectories.pdf", "mission.html"):
        assert (out / name).is_file()
    page = (out / "mission.html").read_text()
    assert (
        page.count('<path class="path" data-method=') == len(expected)
        and "(mission.html)" in (out / "REPORT.md").read_text()
    )
    viewed = CliRunner().invoke(main, ["view", str(out), "--out", str(tmp_path / "again.html")])
    assert viewed.exit_code == 0 and f"{len(expected)} mission(s)" in viewed.output
    learned = sorted(n for n in expected if n.startswith("SAC"))
    checkpoints = sorted(out.glob("jobs/*/run/checkpoint.msgpack"))
    assert len(checkpoints) == len(learned)  # SAC in each setup, run as the reproduction's jobs
    guided = [n for n in learned if n.endswith("(planner-guided)")]
    assert len(sorted(out.glob("jobs/*/run/prior.json"))) == len(guided)  # the guided runs' teachers
    report = (out / "REPORT.md").read_text()
    assert "| planner + MA | yes |" in report and "lower bound (MA)" in report
    # what the learned rows depend on: the machine, recorded in the results and named in the report
    assert results["environment"]["cpu_isa"] is not None and results["environment"]["versions"]["jax"]
    assert "Computed on " in report and "move between CPUs" in report
    antennas = {m["antenna"] for m in results["methods"].values()}
    planner = {a: results["methods"][f"planner + {a.upper()}"]["mission_time_s"] for a in antennas}
    finished = [m for n, m in results["methods"].items() if m["all_read"] and not n.startswith("planner")]
    assert finished  # the nearest-neighbour baseline reads every BD, whatever SAC did
    for name in expected:  # the shipped policy reads every BD by construction (a BD per step)
        if name.startswith("generalist policy"):
            assert results["methods"][name]["all_read"]
    for m in finished:  # each ratio is its mission time over the same antenna's planner
        assert m["vs_planner"] == pytest.approx(m["mission_time_s"] / planner[m["antenna"]])
    assert "SAC + MA (planner-guided)" in result.output
    # every learned label names its setup, in the JSON, the report and the viewer's buttons
    buttons = re.findall(r'<button class="method-button" data-index="\d+">([^<]*)</button>', page)
    for labels in (list(results["methods"]), buttons):
        names = [name for name in labels if name.startswith("SAC")]
        assert len(names) == len(learned)
        assert all(n.endswith(("(planner-guided)", "(paper setup)")) for n in names)
    assert "| SAC + MA (planner-guided) |" in report and "| SAC + MA (paper setup) |" in report
    assert "| SAC + MA |" not in report
    # a second run finds the finished training runs and does not train again
    mtimes = [c.stat().st_mtime for c in checkpoints]
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 0, again.output
    assert [c.stat().st_mtime for c in checkpoints] == mtimes
