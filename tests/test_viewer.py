"""The mission viewer: sources, page content, bad input, and a real headless Chromium."""

import json
import os
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

import hand_episodes as hand
from browser import Browser, find_chromium
from mauav.cli import main
from mauav.reports.missions import load_missions
from mauav.reports.viewer import mission_data, render_html

ARTIFACTS = Path(__file__).resolve().parents[1] / "test-artifacts"


@pytest.fixture(scope="module")
def plan_files(tmp_path_factory):
    """The planner's MA and FPA missions on the paper's layout (K = 20), saved as `mauav plan` writes them."""
    root = tmp_path_factory.mktemp("plans")
    files = {}
    for antenna in ("ma", "fpa"):
        path = root / f"plan_{antenna}.json"
        args = [
            "plan",
            "--layout-seed",
            "0",
            "--antenna",
            antenna,
            "--time-limit",
            "0.5",
            "--bound-time",
            "0",
        ]
        result = CliRunner().invoke(main, [*args, "--save-trajectory", str(path)])
        assert result.exit_code == 0, result.output
        files[antenna] = path
    return files


def test_page_holds_every_bd_hover_point_and_path(plan_files, tmp_path):
    out = tmp_path / "view.html"
    result = CliRunner().invoke(main, ["view", str(plan_files["ma"]), "--out", str(out)])
    assert result.exit_code == 0, result.output
    page = out.read_text()
    saved = json.loads(plan_files["ma"].read_text())
    assert len(re.findall(r'class="bd[" ]', page)) == saved["summary"]["num_bds"] == 20
    assert len(re.findall(r'class="hover-point"', page)) == saved["summary"]["hover_points"]
    assert page.count('<path class="path" data-method="planner + MA"') == 1
    # read steps on the BDs are the hover points' steps
    hover = {int(s) for s in re.findall(r'class="hover-point" data-step="(\d+)"', page)}
    read = {int(s) for s in re.findall(r'data-read-step="(-?\d+)"', page)}
    assert read <= hover and -1 not in read
    # self-contained: no script, style, image or link loaded from anywhere
    assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', page)
    assert not re.search(r"https?://", page.replace('xmlns="http://www.w3.org/2000/svg"', ""))
    assert "default-src 'none'" in page  # and the page itself forbids any load


def test_default_output_and_bad_sources(plan_files, tmp_path):
    result = CliRunner().invoke(main, ["view", str(plan_files["fpa"])])
    assert result.exit_code == 0 and plan_files["fpa"].with_suffix(".html").is_file()
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    for source, message in (
        (tmp_path / "none", "does not exist"),
        (bad, "not readable JSON"),
        (tmp_path, "not a mauav run, reproduction or training-run directory"),
    ):
        result = CliRunner().invoke(main, ["view", str(source)])
        assert result.exit_code != 0 and message in result.output, result.output
        assert len(result.output.strip().splitlines()) == 1
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"a": 1}))
    result = CliRunner().invoke(main, ["view", str(other)])
    assert result.exit_code != 0 and "not a mission file" in result.output


def test_mission_data_counts_steps_from_one(plan_files):
    (mission,) = load_missions(plan_files["ma"])
    data = mission_data(mission)
    assert len(data["positions"]) == len(data["served"]) + 1
    assert data["steerable"] and data["radius_m"] > 0
    assert all(1 <= r <= len(data["served"]) for r in data["read_step"])
    (fpa,) = load_missions(plan_files["fpa"])
    assert not mission_data(fpa)["steerable"] and mission_data(fpa)["radius_m"] > 0


@pytest.mark.skipif(
    find_chromium() is None and not os.environ.get("CI"), reason="no chromium (CI installs it)"
)
def test_the_page_in_a_real_browser(plan_files, tmp_path):
    """Open the file in headless Chromium: count elements, drag the slider, play, switch method, screenshot."""
    executable = find_chromium()
    assert executable is not None, "CI must have chromium: .ci/run installs it"
    missions = load_missions(plan_files["ma"]) + load_missions(plan_files["fpa"])
    page = tmp_path / "mission.html"
    page.write_text(render_html(missions, "planner, MA and FPA, paper layout"))
    summaries = [json.loads(plan_files[a].read_text())["summary"] for a in ("ma", "fpa")]
    with Browser(executable) as browser:
        browser.open(page)
        count = "document.querySelectorAll('g.method[data-method=\"{}\"] {}').length"
        for mission, summary in zip(missions, summaries, strict=True):
            assert browser.evaluate(count.format(mission.method, ".bd")) == summary["num_bds"]
            assert browser.evaluate(count.format(mission.method, ".hover-point")) == summary["hover_points"]
        assert browser.evaluate("document.querySelectorAll('path.path[data-method]').length") == 2
        # the page opens at the end of the first method's mission
        last = len(missions[0].trajectory["positions_m"]) - 1
        assert browser.evaluate("Number(document.getElementById('step').value)") == last
        uav = "[Number(document.getElementById('uav').getAttribute('cx')), Number(document.getElementById('uav').getAttribute('cy'))]"
        at_end = browser.evaluate(uav)
        # a real click a quarter of the way along the slider moves it, and the UAV with it
        rect = browser.evaluate("JSON.stringify(document.getElementById('step').getBoundingClientRect())")
        rect = json.loads(rect)
        browser.click(rect["x"] + 0.25 * rect["width"], rect["y"] + rect["height"] / 2)
        step = browser.evaluate("Number(document.getElementById('step').value)")
        assert 0 < step < last
        moved = browser.evaluate(uav)
        x, y = missions[0].trajectory["positions_m"][step]
        assert moved != at_end and moved == pytest.approx([x, missions[0].side_m - y], abs=0.01)
        assert (
            browser.evaluate("document.getElementById('step-label').textContent") == f"step {step} of {last}"
        )
        # time so far is the sum of the first `step` steps
        shown = browser.evaluate("document.getElementById('time-total').textContent")
        t = missions[0].trajectory
        so_far = sum(t[k][i] for k in ("fly_time_s", "ma_time_s", "read_time_s") for i in range(step))
        assert shown.startswith(f"{so_far:.2f} of ")
        # play advances the slider
        play = json.loads(
            browser.evaluate("JSON.stringify(document.getElementById('play').getBoundingClientRect())")
        )
        browser.click(play["x"] + play["width"] / 2, play["y"] + play["height"] / 2)
        browser.send(
            "Runtime.evaluate", {"expression": "new Promise(r => setTimeout(r, 1300))", "awaitPromise": True}
        )
        assert browser.evaluate("Number(document.getElementById('step').value)") > step
        # a click on the second method's button switches the map to it
        button = json.loads(
            browser.evaluate(
                "JSON.stringify(document.querySelector('.method-button[data-index=\"1\"]').getBoundingClientRect())"
            )
        )
        browser.click(button["x"] + 5, button["y"] + 5)
        visible = "getComputedStyle(document.querySelector('g.method[data-index=\"{}\"]')).display"
        assert browser.evaluate(visible.format(1)) != "none" and browser.evaluate(visible.format(0)) == "none"
        assert browser.evaluate("document.getElementById('method-title').textContent").startswith(
            "planner + FPA"
        )
        # the side-by-side panel: one small map per mission, a click selects that mission on the big map
        assert browser.evaluate("document.querySelectorAll('#compare .compare-map').length") == 2
        small = json.loads(
            browser.evaluate(
                "JSON.stringify(document.querySelector('.compare-map[data-index=\"0\"]').getBoundingClientRect())"
            )
        )
        browser.click(small["x"] + 20, small["y"] + 20)
        assert browser.evaluate(visible.format(0)) != "none" and browser.evaluate(visible.format(1)) == "none"
        # the title names the layout, K and L; the axes have ticks in metres
        heading = browser.evaluate("document.querySelector('h1').textContent")
        k, side = summaries[0]["num_bds"], missions[0].side_m
        assert f"K = {k} BDs" in heading and f"L = {side:g} m" in heading and "layout " in heading
        ticks = browser.evaluate(
            "Array.from(document.querySelectorAll('#map .tick-label')).map(t => t.textContent)"
        )
        assert "0" in ticks and f"{side:g}" in ticks and len(ticks) >= 6
        # no two hover-point labels overlap (their boxes in the map's own units)
        overlaps = browser.evaluate(
            """(() => { let n = 0; document.querySelectorAll('g.method').forEach(g => {
              const b = Array.from(g.querySelectorAll('.hover-point text')).map(t => t.getBBox());
              for (let i = 0; i < b.length; i++) for (let j = i + 1; j < b.length; j++) {
                const w = Math.min(b[i].x + b[i].width, b[j].x + b[j].width) - Math.max(b[i].x, b[j].x);
                const h = Math.min(b[i].y + b[i].height, b[j].y + b[j].height) - Math.max(b[i].y, b[j].y);
                if (w > 0.05 && h > 0.05) n++; } }); return n; })()"""
        )
        assert overlaps == 0
    # the controls are on screen at 1024 x 700 without scrolling
    with Browser(executable, width=1024, height=700) as small_screen:
        small_screen.open(page)
        bottom = small_screen.evaluate(
            "Math.max(document.getElementById('play').getBoundingClientRect().bottom,"
            " document.getElementById('step').getBoundingClientRect().bottom)"
        )
        assert 0 < bottom <= 700, bottom
    with Browser(executable) as browser:
        # a deep link opens a given method and step
        browser.open(page, "#method=0&step=3")
        assert browser.evaluate("Number(document.getElementById('step').value)") == 3
        browser.screenshot(ARTIFACTS / "viewer.png")
        urls = browser.requested_urls()
    assert (ARTIFACTS / "viewer.png").stat().st_size > 10_000
    assert urls and all(u.startswith(("file:", "data:", "about:")) for u in urls), urls


PAYLOADS = (
    "</script><script>window.__pwned = 1</script>",
    "<!--<script>alert(2)//",
    '"><img src=x onerror="window.__pwned = 2">',
    "line\u2028separator\u2029and & ampersand </style>",
)


def test_strings_in_the_page_are_inert():
    import dataclasses

    from mauav.reports.missions import Mission

    trajectory = hand.one_step_trajectory()
    base = Mission("m", "ma", trajectory, 200.0, 36.0)
    missions = [dataclasses.replace(base, method=p) for p in PAYLOADS]
    page = render_html(missions, " | ".join(PAYLOADS), notes=list(PAYLOADS))
    assert "'unsafe-inline'; img-src" not in page and "script-src 'sha256-" in page
    # nothing but the viewer's two script elements: the data and the code
    assert page.count("<script") == 2 and page.count("</script>") == 2
    data = page.split('<script type="application/json" id="mission-data">')[1].split("</script>")[0]
    assert json.loads(data)["methods"][1]["method"] == PAYLOADS[1]
    assert not any(c in data for c in "<>&\u2028\u2029")


@pytest.mark.skipif(
    find_chromium() is None and not os.environ.get("CI"), reason="no chromium (CI installs it)"
)
def test_payloads_in_every_string_field_leave_the_page_working_in_a_browser(plan_files, tmp_path):
    import dataclasses

    executable = find_chromium()
    assert executable is not None, "CI must have chromium: .ci/run installs it"
    (mission,) = load_missions(plan_files["ma"])
    missions = [dataclasses.replace(mission, method=p) for p in PAYLOADS]
    page = tmp_path / "payloads.html"
    page.write_text(render_html(missions, " | ".join(PAYLOADS), notes=list(PAYLOADS)))
    with Browser(executable) as browser:
        browser.open(page)
        # the script ran (the slider was set up from the data) and every method is drawn
        assert browser.evaluate("Number(document.getElementById('step').max)") > 0
        assert browser.evaluate("document.querySelectorAll('g.method').length") == len(PAYLOADS)
        buttons = browser.evaluate(
            "JSON.stringify([...document.querySelectorAll('.method-button')].map(b => b.textContent))"
        )
        assert json.loads(buttons) == list(PAYLOADS)  # shown as text, never parsed as markup
        assert browser.evaluate("document.getElementById('method-title').textContent").startswith(PAYLOADS[0])
        notes = browser.evaluate(
            "JSON.stringify([...document.querySelectorAll('p.warning')].map(p => p.textContent))"
        )
        assert json.loads(notes) == list(PAYLOADS)
        assert browser.evaluate("document.title") == " | ".join(PAYLOADS)
        # nothing injected is live: no image, no extra script, no flag set
        assert browser.evaluate("document.images.length") == 0
        assert browser.evaluate("document.scripts.length") == 2
        assert browser.evaluate("typeof window.__pwned") == "undefined"
