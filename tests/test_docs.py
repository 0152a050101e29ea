"""The docs as reference: every quoted number has a committed source, the command reference is the
command line's own, and every ``--help`` has an example."""

import importlib.util
import json
import re
from pathlib import Path

from click.testing import CliRunner

from mauav import __version__
from mauav.cli import main
from mauav.cli.main import COMMANDS, EXAMPLES

ROOT = Path(__file__).resolve().parents[1]


def _numbers_module():
    spec = importlib.util.spec_from_file_location("docs_numbers", ROOT / "benchmarks" / "docs_numbers.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_quoted_number_comes_from_a_results_file_of_this_release_or_is_marked_history():
    numbers = _numbers_module()
    assert numbers.current_version() == __version__
    assert numbers.results_files(), "no results file of this release in benchmarks/results/"
    assert numbers.unsourced() == []


def test_a_number_changed_by_hand_fails_the_check():
    numbers = _numbers_module()
    readme = (ROOT / "README.md").read_text()
    baseline = numbers.unsourced(texts={"README.md": readme})
    quoted = [
        t
        for t in numbers.quoted_numbers(readme)
        if t[1].endswith("x") and f"README.md:{t[0]}: {t[1]}" not in baseline
    ]
    assert quoted, "the README quotes no sourced ratio to change"
    _, token, value, _ = quoted[0]
    changed = readme.replace(token, f"{value + 0.3:.3f}x", 1)
    assert any(f": {value + 0.3:.3f}x" in p for p in numbers.unsourced(texts={"README.md": changed}))
    # the same number inside a history region naming an older release is not checked
    marked = readme.replace(token, f"<!-- history: 0.1.0 -->{value + 0.3:.3f}x<!-- /history -->", 1)
    assert numbers.unsourced(texts={"README.md": marked}) == baseline


def test_every_results_file_names_its_command_and_release():
    for path in sorted((ROOT / "benchmarks" / "results").glob("*.json")):
        doc = json.loads(path.read_text())
        assert isinstance(doc.get("mauav_version"), str), path.name
        assert "command" in doc or path.name.endswith(".summary.json"), path.name


def test_history_regions_name_an_earlier_release():
    current = tuple(int(p) for p in __version__.split("."))
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = page.read_text()
        assert text.count("<!-- history:") == text.count("<!-- /history -->"), page.name
        for version in re.findall(r"<!-- history: (\d+\.\d+\.\d+) -->", text):
            assert tuple(int(p) for p in version.split(".")) < current, (page.name, version)


def test_the_command_reference_is_the_command_lines_own():
    from mauav.cli.reference import render_reference

    assert (ROOT / "docs" / "commands.md").read_text() == render_reference(), (
        "docs/commands.md is stale: python -m mauav.cli.reference > docs/commands.md"
    )


def test_every_commands_help_ends_with_an_example():
    assert set(EXAMPLES) == set(COMMANDS)
    for name in COMMANDS:
        result = CliRunner().invoke(main, [name, "--help"])
        assert result.exit_code == 0 and "Examples:" in result.output, name
        assert all(line in result.output for line in EXAMPLES[name]), name
