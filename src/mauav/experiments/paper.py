"""The paper's experiments as lists of jobs (data only; ``figures.py`` draws them).

| experiment | paper | jobs |
|---|---|---|
| curves | Fig. 2 | SAC and AC x MA and FPA on the fixed layout (K = 20, L = 200) |
| vs-k | Fig. 3 | K in {10, 15, 20, 25, 30}, L = 200: every method |
| vs-l | Fig. 4 | K = 20, L in {100, 150, 200, 250, 300}: every method |
| trajectories | Fig. 5 | K = 20, L = 200: every method (shares the curves' runs) |
| headline | text | every method on the Fig. 5 layout and on held-out layouts |
| ablation | (ours) | SAC in ``guided`` taken apart, MA and FPA, on 3 layouts (never in the default list) |

Methods: SAC and AC with the MA and the FPA (learned, several seeds vmapped
per job), and the planner with the MA and the FPA.
"""

import dataclasses
from typing import Any

from mauav.agents.registry import get_algorithm
from mauav.config import Config, ConfigError, preset
from mauav.runs.jobs import Job
from mauav.runs.setups import SETUP_PAPER, apply_setup, get_setup

EXPERIMENTS = ("curves", "vs-k", "vs-l", "trajectories", "headline")
"""What ``mauav reproduce`` runs when no experiment is named."""
EXTRA_EXPERIMENTS = ("ablation",)
"""Run only when named: they span several learning setups."""
ALL_EXPERIMENTS = EXPERIMENTS + EXTRA_EXPERIMENTS
ABLATION_SETUPS = ("paper", "guided-rl", "guided-bc", "guided-prior", "guided")
"""The ablation's learners, from no help to the whole ``guided`` setup (``runs/setups.py``)."""
ABLATION_LAYOUTS = (0, 100, 101)
"""The Fig. 5 layout (used to choose ``guided``'s settings) and two held-out layouts never used for a choice
(the headline's first three, so the two share jobs)."""
K_VALUES = (10, 15, 20, 25, 30)
L_VALUES = (100.0, 150.0, 200.0, 250.0, 300.0)
LEARNED = (("sac", "ma"), ("sac", "fpa"), ("ac", "ma"), ("ac", "fpa"))
PLANNED = ("ma", "fpa")
FIG5_LAYOUT = 0


@dataclasses.dataclass(frozen=True)
class Budget:
    """Training budget of a reproduction."""

    name: str
    steps: dict[str, int]
    """Environment steps per seed, by algorithm name."""
    seeds: int
    held_out_layouts: int


BUDGETS = {
    "tiny": Budget("tiny", {"sac": 1_500, "ac": 16_000}, seeds=1, held_out_layouts=1),  # smoke tests
    "quick": Budget("quick", {"sac": 40_000, "ac": 1_000_000}, seeds=2, held_out_layouts=2),
    "default": Budget("default", {"sac": 100_000, "ac": 2_000_000}, seeds=3, held_out_layouts=3),
    "full": Budget("full", {"sac": 250_000, "ac": 5_000_000}, seeds=5, held_out_layouts=5),
}
"""The paper trained for about 3M (SAC) and 10M (AC) steps; ``full`` is 250k / 5M (docs/agents.md)."""


def _scenario(k: int = 20, side: float = 200.0, base: Config | None = None) -> dict[str, Any]:
    base = base or preset("paper")
    return base.with_overrides({"scenario.num_bds": k, "scenario.side_m": side}).to_dict()


def _agent(algo: str, budget: Budget, setup_values: dict[str, Any] | None = None) -> dict[str, Any]:
    algorithm = get_algorithm(algo)
    values: dict[str, Any] = {**(setup_values or {}), "total_steps": budget.steps[algo]}
    defaults = algorithm.config_class()
    if hasattr(defaults, "learning_starts"):  # a short budget must still learn
        values["learning_starts"] = min(defaults.learning_starts, budget.steps[algo] // 4)
    return algorithm.config_dict(algorithm.make_config(values))


def learn_job(
    algo: str, antenna: str, scenario: dict[str, Any], layout_seed: int, budget: Budget, setup: str
) -> Job:
    """One learner (``algo`` with ``antenna``) in the learning ``setup`` on one scenario and layout."""
    sections = tuple(dict.fromkeys(a for a, _ in LEARNED))  # every algorithm's --set section
    learn_config, setup_agents = apply_setup(get_setup(setup), Config.from_dict(scenario), sections)
    agent = _agent(algo, budget, setup_agents[algo])
    # about 20 log windows, each a whole number of the algorithm's iterations (the run refuses others)
    per_iter = get_algorithm(algo).make_config(agent).steps_per_iteration
    log = max(1_000, budget.steps[algo] // 20) // per_iter * per_iter or per_iter
    return Job(
        kind="learn",
        antenna=antenna,
        scenario=learn_config.to_dict(),
        layout_seed=layout_seed,
        algo=algo,
        agent=agent,
        seeds=budget.seeds,
        log_interval_steps=log,
        setup=setup,
    )


def method_jobs(
    scenario: dict[str, Any], layout_seed: int, budget: Budget, setup: str = SETUP_PAPER
) -> list[Job]:
    """Every method on one scenario and layout; the learners in the learning ``setup``."""
    jobs = [learn_job(algo, antenna, scenario, layout_seed, budget, setup) for algo, antenna in LEARNED]
    jobs += [Job(kind="plan", antenna=a, scenario=scenario, layout_seed=layout_seed) for a in PLANNED]
    return jobs


def ablation_jobs(budget: Budget, base: Config | None = None) -> dict[str, list[Job]]:
    """SAC in each of :data:`ABLATION_SETUPS` with the MA and the FPA, and the planner, by layout."""
    scenario = _scenario(base=base)
    return {
        f"layout={seed}": [
            *(
                learn_job("sac", a, scenario, seed, budget, setup)
                for setup in ABLATION_SETUPS
                for a in PLANNED
            ),
            *(Job(kind="plan", antenna=a, scenario=scenario, layout_seed=seed) for a in PLANNED),
        ]
        for seed in ABLATION_LAYOUTS
    }


def experiment_jobs(
    name: str, budget: Budget, base: Config | None = None, setup: str = SETUP_PAPER
) -> dict[str, list[Job]]:
    """The jobs of experiment ``name`` in the learning ``setup``, grouped by point (``"K=10"``, ...)."""
    point = lambda scenario, layout: method_jobs(scenario, layout, budget, setup)  # noqa: E731
    if name in ("curves", "trajectories"):
        return {"K=20 L=200": point(_scenario(base=base), FIG5_LAYOUT)}
    if name == "vs-k":
        return {f"K={k}": point(_scenario(k, base=base), FIG5_LAYOUT) for k in K_VALUES}
    if name == "vs-l":
        return {f"L={side:g}": point(_scenario(side=side, base=base), FIG5_LAYOUT) for side in L_VALUES}
    if name == "headline":
        seeds = [FIG5_LAYOUT, *range(100, 100 + budget.held_out_layouts)]
        return {f"layout={s}": point(_scenario(base=base), s) for s in seeds}
    if name == "ablation":
        return ablation_jobs(budget, base)
    raise ConfigError(f"unknown experiment {name!r}; allowed: {', '.join(ALL_EXPERIMENTS)}")


def budget_for(name: str, seeds: int | None = None) -> Budget:
    if name not in BUDGETS:
        raise ConfigError(f"unknown budget {name!r}; allowed: {', '.join(BUDGETS)}")
    budget = BUDGETS[name]
    if seeds is not None:
        if seeds < 1:
            raise ConfigError(f"--seeds = {seeds} is invalid: allowed is an integer >= 1")
        budget = dataclasses.replace(budget, seeds=seeds)
    return budget
