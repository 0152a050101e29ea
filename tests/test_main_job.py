"""The main job, end to end at a tiny budget."""

import json

from click.testing import CliRunner

from mauav.cli import main


def test_main_job_reports_every_method_and_resumes(tmp_path):
    out = tmp_path / "main"
    args = ["run", "--sac-steps", "2000", "--out", str(out), "--quiet", "--set", "scenario.num_bds=8"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    results = json.loads((out / "results.json").read_text())
    assert set(results["methods"]) == {
        "SAC + MA",
        "SAC + FPA",
        "planner + MA",
        "planner + FPA",
        "nearest neighbour + MA",
    }
    assert results["methods"]["planner + MA"]["all_read"]
    for name in ("REPORT.md", "trajectories.png", "trajectories.pdf", "sac-ma/checkpoint.msgpack"):
        assert (out / name).is_file()
    report = (out / "REPORT.md").read_text()
    assert "| planner + MA | yes |" in report and "lower bound (MA)" in report
    assert "SAC + FPA" in result.output
    # a second run finds the finished training runs and does not train again
    mtime = (out / "sac-ma" / "checkpoint.msgpack").stat().st_mtime
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 0, again.output
    assert (out / "sac-ma" / "checkpoint.msgpack").stat().st_mtime == mtime
