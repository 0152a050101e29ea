"""The spec of a training run: what defines it, how two specs differ, and what a run refuses or
warns about before it starts."""

import dataclasses
import json
from pathlib import Path
from typing import Any

from mauav.agents.registry import Algorithm, get_algorithm
from mauav.config import Config, ConfigError
from mauav.physics.antennas import AntennaModel, get_antenna


def uses_teacher(agent: dict[str, Any] | None) -> bool:
    """Whether hyperparameters ``agent`` make the learner learn from the planner (prior data)."""
    return bool(agent) and agent.get("prior_data", "none") != "none"


def learned_label(algo: str, antenna: str, setup: str | None = None, teacher: bool = False) -> str:
    """The label of a learned method, naming what produced it: ``"SAC + MA (planner-guided)"`` (it
    learned from the planner), ``"AC + MA (guided MDP, no teacher)"``, ``"SAC + MA (paper setup)"``;
    ``"SAC + MA"`` only where no setup is known (a hand-made spec). The one rule every table, figure,
    JSON file and page uses."""
    from mauav.runs.setups import SETUPS

    base = f"{get_algorithm(algo).label} + {get_antenna(antenna).label}"
    if setup is None:
        return base
    return f"{base} ({SETUPS[setup].label_for(teacher) if setup in SETUPS else setup})"


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Everything that defines a training run."""

    algo: str  # a registered algorithm's name
    antenna: str  # a registered antenna's name
    agent: dict[str, Any]  # the algorithm's hyperparameters (fields of its config class)
    scenario: dict[str, Any]  # Config.to_dict()
    layout_seed: int | None = 0  # None with random_layouts
    random_layouts: bool = False
    seeds: int = 1
    seed_base: int = 0
    log_interval_steps: int = 5_000
    setup: str | None = None  # the learning setup the spec was built in (runs/setups.py), for its label

    @property
    def algorithm(self) -> Algorithm:
        return get_algorithm(self.algo)

    @property
    def antenna_model(self) -> AntennaModel:
        return get_antenna(self.antenna)

    @property
    def label(self) -> str:
        """``"SAC + MA"``."""
        return learned_label(self.algo, self.antenna, self.setup, uses_teacher(self.agent))

    def agent_config(self) -> Any:
        return self.algorithm.make_config(self.agent)

    def config(self) -> Config:
        return Config.from_dict(self.scenario)

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def load_spec(out: Path) -> RunSpec:
    path = out / "run.json"
    if not path.is_file():
        raise ConfigError(f"{str(out)!r} is not a run directory (no run.json)")
    try:
        return RunSpec(**json.loads(path.read_text()))
    except (json.JSONDecodeError, TypeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{str(path)!r} is corrupt: {err}") from None


def _with_defaults(spec: RunSpec) -> dict[str, Any]:
    """``spec`` as JSON with every agent and scenario field a later version added at its default
    (so a run saved before a field existed still matches a request that leaves it at its default)."""
    data = spec.to_json()
    try:
        algorithm = get_algorithm(spec.algo)
        data["agent"] = {**algorithm.config_dict(algorithm.config_class()), **data["agent"]}
    except (ConfigError, TypeError):
        pass
    try:
        full = Config.from_dict(data["scenario"]).to_dict()
        data["scenario"] = {s: {**full.get(s, {}), **data["scenario"].get(s, {})} for s in full}
    except (ConfigError, TypeError, AttributeError):
        pass
    return data


def spec_differences(saved: RunSpec, requested: RunSpec, with_total_steps: bool = False) -> list[str]:
    """``"field: saved -> requested"`` for every field that differs (the agent's total_steps aside,
    unless ``with_total_steps``).

    A field missing from either (saved by an earlier version) counts as its default.
    """
    out = []
    a, b = _with_defaults(saved), _with_defaults(requested)
    skip = () if with_total_steps else ("total_steps",)
    for key in a:
        if key == "agent":
            agent_a = {k: v for k, v in a[key].items() if k not in skip}
            agent_b = {k: v for k, v in b[key].items() if k not in skip}
            out += dict_differences(agent_a, agent_b, saved.algo)
        elif key == "scenario":
            out += dict_differences(a[key], b[key])
        elif key == "setup":  # a label of the spec: what a setup changes is in agent and scenario
            continue
        elif a[key] != b[key]:
            out.append(f"{key}: {a[key]!r} -> {b[key]!r}")
    return out


def dict_differences(saved: dict[str, Any], requested: dict[str, Any], prefix: str = "") -> list[str]:
    """``"key.name: saved -> requested"`` for every leaf that differs between two nested dicts (a key
    missing from one side reads as None), sorted within each level: the one way every run's resume
    check names what differs."""
    out = []
    for name in sorted(set(saved) | set(requested)):
        a, b = saved.get(name), requested.get(name)
        key = f"{prefix}.{name}" if prefix else name
        if isinstance(a, dict) and isinstance(b, dict):
            out += dict_differences(a, b, key)
        elif a != b:
            out.append(f"{key}: {a!r} -> {b!r}")
    return out


def check_spec(spec: RunSpec) -> None:
    """Refuse a spec whose log interval is not a whole number of the algorithm's iterations, or whose
    seed count cannot fit in memory (one :class:`ConfigError` line each)."""
    if isinstance(spec.seeds, bool) or not isinstance(spec.seeds, int) or spec.seeds < 1:
        raise ConfigError(f"seeds = {spec.seeds!r} is invalid: allowed is an integer >= 1")
    interval = spec.log_interval_steps
    if isinstance(interval, bool) or not isinstance(interval, int) or interval < 1:
        raise ConfigError(f"log interval = {interval!r} is invalid: allowed is an integer >= 1")
    per_iter = spec.agent_config().steps_per_iteration
    if interval % per_iter:
        raise ConfigError(
            f"--log-interval = {interval} is invalid: it must be a multiple of {per_iter}, the env steps "
            f"of one {spec.algo} iteration (e.g. {max(per_iter, interval // per_iter * per_iter)})"
        )


def run_warnings(spec: RunSpec) -> list[str]:
    """One line for each thing about ``spec`` a user would not expect: a run that never updates."""
    agent = spec.agent_config()
    first = getattr(agent, "first_update_iteration", None)
    if first is not None and agent.total_steps // agent.steps_per_iteration <= first:
        return [
            f"this run never updates its networks: {spec.algo}.learning_starts = {agent.learning_starts} "
            f"(and batch_size = {agent.batch_size}) is not below its {agent.total_steps} steps, so its "
            "losses and alpha stay at their initial values; give more --steps or a smaller learning_starts"
        ]
    return []
