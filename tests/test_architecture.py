"""The layering is a checked contract (pyproject.toml's import-linter contracts), and it can fail."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytest.importorskip("importlinter")


def _lint(config: Path, cwd: Path) -> subprocess.CompletedProcess:
    code = (
        "import sys; from importlinter.cli import lint_imports; "
        f"sys.exit(lint_imports(config_filename={str(config)!r}, no_cache=True, no_logo=True))"
    )
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, env={"PYTHONPATH": str(cwd)}
    )


def test_the_package_keeps_its_layers():
    result = _lint(ROOT / "pyproject.toml", ROOT / "src")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "3 kept, 0 broken" in result.stdout


def test_the_contracts_catch_an_upward_import_and_file_io(tmp_path):
    """The same contracts on a toy package that breaks both: the linter must say so."""
    pkg = tmp_path / "toy"
    for sub in (
        "",
        "cli",
        "experiments",
        "reports",
        "runs",
        "agents",
        "planners",
        "generalist",
        "env",
        "physics",
    ):
        (pkg / sub).mkdir(parents=True, exist_ok=True)
        (pkg / sub / "__init__.py").write_text("")
    for name in (
        "policy",
        "scenario_file",
        "config",
        "units",
        "fileio",
        "interrupts",
        "jax_setup",
        "exported",
        "registration",
        "provenance",
        "planning",
        "checkpoint",
        "hyperparameters",
    ):
        (pkg / f"{name}.py").write_text("")
    (pkg / "physics" / "link.py").write_text("import toy.env\n")  # physics reaching up into env
    (pkg / "agents" / "io_use.py").write_text("import json\n")  # file I/O in agents
    text = (ROOT / "pyproject.toml").read_text()
    contracts = tomllib.loads(text)["tool"]["importlinter"]
    assert contracts["root_package"] == "mauav"
    toy = text[text.index("[tool.importlinter]") : text.index("[tool.ruff]")].replace("mauav", "toy")
    (tmp_path / "contracts.toml").write_text(toy)
    result = _lint(tmp_path / "contracts.toml", tmp_path)
    assert result.returncode != 0
    assert "1 kept, 2 broken" in result.stdout, result.stdout
    assert "toy.physics.link -> toy.env" in result.stdout
    assert "toy.agents.io_use -> json" in result.stdout


def _imports_after(code: str) -> set[str]:
    script = f"import sys\n{code}\nprint(' '.join(sorted(m.split('.')[0] for m in sys.modules)))"
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    return set(result.stdout.split())


@pytest.mark.parametrize(
    "command",
    ["", "run", "link-budget", "simulate", "plan", "train", "evaluate", "reproduce", "figures", "view"],
)
def test_help_starts_no_jax(command):
    """`mauav --help` and every `mauav X --help` import neither JAX nor the learning stack (help is instant)."""
    args = [command, "--help"] if command else ["--help"]
    loaded = _imports_after(
        f"from mauav.cli import main\ntry:\n    main({args!r})\nexcept SystemExit:\n    pass"
    )
    assert not loaded & {"jax", "flax", "optax", "gymnax", "matplotlib"}, loaded & {"jax", "flax", "optax"}


def test_link_budget_does_not_import_the_learning_stack():
    loaded = _imports_after(
        "from mauav.cli import main\ntry:\n    main(['link-budget', '--json'])\nexcept SystemExit:\n    pass"
    )
    assert "jax" in loaded and not loaded & {"flax", "optax", "gymnax"}
