"""What every planning method shares: its options, its result (flown once in the env), and its interface.

A planner (``planning.py`` registers them by name) turns a layout into a
:class:`PlanResult`: hover points in visiting order with the MA's initial
angles there. :func:`flown_plan` flies those hover points once in the
package's env (``rollout_actions``) and keeps the actions, the trajectory and
the mission summary with the plan, so no caller flies it again: the CLI
prints the summary, saves the trajectory and the plan file from it.
"""

import dataclasses
import math
from typing import Any, Protocol

import numpy as np

from mauav.config import Config, ConfigError
from mauav.env import Layout, make_env
from mauav.env.rollout import (
    MissionSummary,
    Trajectory,
    prepare_action_batch,
    rollout_action_batch,
    rollout_actions,
)
from mauav.physics.antennas import AntennaModel, get_antenna
from mauav.planners.stop import MaxIterations, MaxRuntime, MultipleCriteria, StoppingCriterion

MARGIN_M = 2e-3
"""Visit points stay this far [m] inside the readable radius, so float32 arrival errors never lose a read."""


class PlannerUnavailable(ConfigError):
    """A planning method cannot serve this antenna or scenario (one line saying why)."""


def default_rounds(num_bds: int) -> int:
    """Rounds of the iterated local search when neither a round count nor a time limit is given.

    30 up to K = 100, then 3,000 / K (at least 10): a round costs more as K grows. Measured on the 2-core
    machine (docs/planner.md "Stopping criteria"): on 4 layouts each, as good as or better than the time
    limit 1 + 0.1 K s that was the default before, in about the same wall time at K = 20 (1.2 s) and
    1-2x it at K = 50 and 100.
    """
    return max(10, min(30, 3000 // max(int(num_bds), 1)))


@dataclasses.dataclass(frozen=True)
class PlannerOptions:
    """Settings of the model-based planners (close-enough, cover, nearest neighbour).

    The search stops after ``max_rounds`` rounds (a bound by work: the same plan under any load) or after ``time_limit_s`` seconds (a bound by the clock: more time, better plans), whichever
    comes first; with neither, after :func:`default_rounds` rounds.
    """

    time_limit_s: float | None = None
    """Wall-time bound [s] of search and refinement (compiling comes before it); None: none."""
    max_rounds: int | None = None
    """Work bound: rounds of the iterated local search; None: :func:`default_rounds` unless a time limit is
    given."""
    method: str = "cetsp"
    """'cetsp' (close-enough tour, the default) or 'cover' (the first planner: fewest hover points)."""
    solver: str = "auto"
    """Open-tour solver: 'auto' (PyVRP if installed), 'pyvrp' or 'local' (built-in 2-opt/Or-opt)."""
    cover_passes: int = 6
    """Cover method: refinement passes at most."""
    refine_passes: int = 10
    """Passes over the hover points of the mission-time refinement (step 3), at most."""
    exact_nodes: int = 20_000
    """Branch-and-bound nodes of the search's exact phase under a work bound (0: none)."""
    window: int = 7
    """Close-enough search: visits per local-search window."""
    keep: int = 24
    """Close-enough search: shortest distinct tours ranked by mission time (the best 3 are refined)."""
    seed: int = 0
    margin_m: float = MARGIN_M
    """Visit points stay this far [m] inside the readable radius (at least the float32 guard, 2 mm)."""

    def __post_init__(self) -> None:
        limit = self.time_limit_s
        if limit is not None and (
            isinstance(limit, bool)
            or not isinstance(limit, int | float)
            or not math.isfinite(limit)
            or limit <= 0
        ):
            raise ConfigError(f"time_limit_s = {limit!r} is invalid: allowed is a number of seconds > 0")
        for name in ("max_rounds", "cover_passes", "refine_passes", "exact_nodes"):
            value = getattr(self, name)
            low = 1 if name == "max_rounds" else 0
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < low):
                raise ConfigError(f"{name} = {value!r} is invalid: allowed is an integer >= {low}")

    @property
    def bounded_by_work(self) -> bool:
        """True when no clock bounds the planner: its plans repeat exactly under any load."""
        return self.time_limit_s is None

    def rounds(self, num_bds: int) -> int | None:
        """The round bound in force (None: the clock alone)."""
        if self.max_rounds is not None:
            return self.max_rounds
        return default_rounds(num_bds) if self.time_limit_s is None else None

    def search_stop(self, num_bds: int) -> StoppingCriterion:
        """The stopping criterion of the order search: the round bound, the clock (0.7 of the time limit:
        the rest goes to the refinement), or both."""
        criteria: list[StoppingCriterion] = []
        rounds = self.rounds(num_bds)
        if rounds is not None:
            criteria.append(MaxIterations(rounds))
        if self.time_limit_s is not None:
            criteria.append(MaxRuntime(0.7 * float(self.time_limit_s)))
        return criteria[0] if len(criteria) == 1 else MultipleCriteria(criteria)

    def describe(self, num_bds: int) -> str:
        """The bound in words, for labels and reports ("120 rounds", "3 s", "120 rounds or 3 s")."""
        parts = []
        rounds = self.rounds(num_bds)
        if rounds is not None:
            parts.append(f"{rounds} rounds")
        if self.time_limit_s is not None:
            parts.append(f"{self.time_limit_s:g} s")
        return " or ".join(parts)


@dataclasses.dataclass(frozen=True)
class PlanResult:
    """Hover points in visiting order, the MA's initial angles there, and the plan flown once in the env."""

    hover_xy_m: np.ndarray  # [H, 2]
    theta_init: np.ndarray  # [H]
    phi_init: np.ndarray  # [H]
    tour_length_m: float
    planning_time_s: float
    method: str = "cetsp"
    actions: np.ndarray | None = None  # [H, 6] physical actions with exact targets (``flown_plan``)
    trajectory: Trajectory | None = None  # the flight of ``actions`` in the env
    summary: MissionSummary | None = None  # its mission, as the env accounted it
    label: str = ""  # what made it, for reports ("planner + MA (120 rounds)")

    def steps(self) -> list[dict[str, float]]:
        """The plan in ``mauav simulate``'s format (target hover points with MA angles)."""
        return plan_steps(self.hover_xy_m, self.theta_init, self.phi_init)

    def to_file(self, antenna: str, layout: Layout | None = None) -> dict[str, Any]:
        """The plan file's content (``mauav simulate --plan``); with ``layout``, its fingerprint, so that
        ``simulate`` refuses the plan on another layout."""
        from mauav.env.layout import layout_fingerprint

        out: dict[str, Any] = {"antenna": antenna}
        if layout is not None:
            out["layout"] = layout_fingerprint(layout)
        return {**out, "steps": self.steps()}


def plan_steps(hover_xy: np.ndarray, theta: np.ndarray, phi: np.ndarray) -> list[dict[str, float]]:
    """Target hover points [H, 2] with MA angles [H] in ``mauav simulate``'s step format."""
    return [
        {"x_m": float(x), "y_m": float(y), "theta_init": float(t), "phi_init": float(p)}
        for (x, y), t, p in zip(hover_xy, theta, phi, strict=True)
    ]


def hover_actions(config: Config, hover_xy: np.ndarray, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Physical actions [H, 6] (a_f, a_r, theta_init, phi_init, x, y) that fly to each hover point exactly.

    The same actions as ``env.plan.plan_to_actions`` of the plan's target steps (each move starts where the
    env's float32 state left the previous one), in closed form: no env step is needed to find them.
    """
    sc = config.scenario
    here = np.float32([sc.start_x_m, sc.start_y_m]).astype(np.float64)
    rows = []
    for (x, y), t, p in zip(np.asarray(hover_xy, np.float64), theta, phi, strict=True):
        dx, dy = x - here[0], y - here[1]
        a_f = min(math.hypot(dx, dy) / sc.max_move_m, 1.0)
        a_r = math.atan2(dy, dx) % (2 * math.pi)
        rows.append([a_f, a_r, float(t), float(p), x, y])
        here = np.float32([x, y]).astype(np.float64)
    return np.asarray(rows, np.float32).reshape(-1, 6)


def flown_plan(
    config: Config, layout: Layout, antenna: "str | AntennaModel", plan: PlanResult, label: str = ""
) -> PlanResult:
    """``plan`` with its actions, trajectory and mission summary: flown once in the env."""
    env, params = make_env(config, get_antenna(antenna), layout)
    actions = hover_actions(config, plan.hover_xy_m, plan.theta_init, plan.phi_init)
    trajectory, summary = rollout_actions(env, params, actions)
    return dataclasses.replace(
        plan, actions=actions, trajectory=trajectory, summary=summary, label=label or plan.label
    )


def prepare_flights(config: Config, layouts: list[Layout], antenna: "str | AntennaModel", steps: int) -> None:
    """Compile ahead, in a background thread, the program :func:`flown_plans` runs for these layouts' plans
    of up to ``steps`` hover points (``env.rollout.prepare_action_batch``)."""
    if layouts:
        env, params = make_env(config, get_antenna(antenna), layouts[0])
        prepare_action_batch(env, params, layouts, steps)


def flown_plans(
    config: Config,
    layouts: list[Layout],
    antenna: "str | AntennaModel",
    plans: list[PlanResult],
    label: str = "",
) -> list[PlanResult]:
    """:func:`flown_plan` of each layout's plan (all of one K), the flights in one program."""
    if not plans:
        return []
    env, params = make_env(config, get_antenna(antenna), layouts[0])
    actions = [hover_actions(config, p.hover_xy_m, p.theta_init, p.phi_init) for p in plans]
    flights = rollout_action_batch(env, params, layouts, actions)
    return [
        dataclasses.replace(p, actions=a, trajectory=t, summary=s, label=label or p.label)
        for p, a, (t, s) in zip(plans, actions, flights, strict=True)
    ]


class Planner(Protocol):
    """A planning method: ``plan(config, layout, antenna, options) -> PlanResult`` (flown once).

    ``plan_batch`` plans several layouts of one K at once (a learned policy batches them on the device;
    a search plans them one after another); ``unavailable`` says, in one line, why the method cannot
    serve an antenna (None: it can); ``options_class`` is its options' dataclass and ``label`` its name in
    reports.
    """

    options_class: type

    def plan(self, config: Config, layout: Layout, antenna: str, options: Any) -> PlanResult: ...

    def plan_batch(
        self, config: Config, layouts: list[Layout], antenna: str, options: Any
    ) -> list[PlanResult]: ...

    def unavailable(self, antenna: str, options: Any) -> str | None: ...

    def label(self, antenna: str, options: Any) -> str: ...
