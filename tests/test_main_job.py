"""The main job, end to end at a tiny budget."""

import json
import re

import pytest
from click.testing import CliRunner

from mauav.cli import main


def test_main_job_reports_every_method_and_resumes(tmp_path):
    out = tmp_path / "main"
    args = ["run", "--sac-steps", "2000", "--out", str(out), "--quiet", "--set", "scenario.num_bds=8"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    results = json.loads((out / "results.json").read_text())
    assert set(results["methods"]) == {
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
    assert results["methods"]["planner + MA"]["all_read"]
    for name in ("REPORT.md", "trajectories.png", "trajectories.pdf", "mission.html"):
        assert (out / name).is_file()
    page = (out / "mission.html").read_text()
    assert (
        page.count('<path class="path" data-method=') == 9
        and "(mission.html)" in (out / "REPORT.md").read_text()
    )
    viewed = CliRunner().invoke(main, ["view", str(out), "--out", str(tmp_path / "again.html")])
    assert viewed.exit_code == 0 and "9 mission(s)" in viewed.output
    checkpoints = sorted(out.glob("jobs/*/run/checkpoint.msgpack"))
    assert len(checkpoints) == 4  # SAC + MA and SAC + FPA in both setups, run as the reproduction's jobs
    assert len(sorted(out.glob("jobs/*/run/prior.json"))) == 2  # the guided runs' planner missions
    report = (out / "REPORT.md").read_text()
    assert "| planner + MA | yes |" in report and "lower bound (MA)" in report
    # what the learned rows depend on: the machine, recorded in the results and named in the report
    assert results["environment"]["cpu_isa"] is not None and results["environment"]["versions"]["jax"]
    assert "Computed on " in report and "move between CPUs" in report
    planner = {a: results["methods"][f"planner + {a.upper()}"]["mission_time_s"] for a in ("ma", "fpa")}
    finished = [m for n, m in results["methods"].items() if m["all_read"] and not n.startswith("planner")]
    assert finished  # the nearest-neighbour baseline reads every BD, whatever SAC did
    for antenna in ("MA", "FPA"):  # the shipped policy reads every BD by construction (a BD per step)
        assert results["methods"][f"generalist policy + {antenna}"]["all_read"]
    for m in finished:  # each ratio is its mission time over the same antenna's planner
        assert m["vs_planner"] == pytest.approx(m["mission_time_s"] / planner[m["antenna"]])
    assert "SAC + FPA (planner-guided)" in result.output
    # every learned label names its setup, in the JSON, the report and the viewer's buttons
    buttons = re.findall(r'<button class="method-button" data-index="\d+">([^<]*)</button>', page)
    for labels in (list(results["methods"]), buttons):
        learned = [name for name in labels if name.startswith("SAC")]
        assert len(learned) == 4 and all(n.endswith(("(planner-guided)", "(paper setup)")) for n in learned)
    assert "| SAC + MA (planner-guided) |" in report and "| SAC + MA (paper setup) |" in report
    assert "| SAC + MA |" not in report
    # a second run finds the finished training runs and does not train again
    mtimes = [c.stat().st_mtime for c in checkpoints]
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 0, again.output
    assert [c.stat().st_mtime for c in checkpoints] == mtimes
