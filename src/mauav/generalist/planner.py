"""The generalist policy as a planner of the registry (``mauav.planning``): options, label, availability.

The policy plans a batch of layouts in one call on the device
(``planning.plan_layouts``); its post-steps (placement, nudge, refinement) are
options. It can serve an antenna only with weights for it: the shipped ones
(``weights.SHIPPED``) or files given in ``weights``.
"""

import dataclasses
import math

from mauav.config import Config, ConfigError
from mauav.env import Layout
from mauav.generalist.planning import DEFAULT_SAMPLES, plan_layouts
from mauav.generalist.symmetries import SYMMETRIES
from mauav.generalist.weights import has_shipped_weights, weights_files
from mauav.physics.antennas import get_antenna
from mauav.planners.base import PlannerUnavailable, PlanResult, flown_plans


@dataclasses.dataclass(frozen=True)
class PolicyOptions:
    """Settings of the generalist policy's planning (``docs/generalist.md`` "Planning")."""

    samples: int = DEFAULT_SAMPLES
    """Candidates per symmetry of the square in best of N (0: greedy only)."""
    place: bool = True
    """Post-step: the hover points moved to the shortest path through the BDs' discs in the policy's order."""
    nudge: bool = False
    """Post-step: each hover point in turn moved to the best of 8 nearby points while the mission falls."""
    refine_s: float = 0.0
    """Post-step: the planner's refinement of the hover points for this long [s] per layout (0: none)."""
    refine_passes: int | None = None
    """The refinement's passes over the hover points at most (a bound by work; None: the time alone)."""
    weights: tuple[str, ...] | None = None
    """Weights files of one antenna (several: an ensemble); None: the shipped ones."""
    seed: int = 0
    """Key of the sampled candidates."""

    def __post_init__(self) -> None:
        if (
            isinstance(self.samples, bool)
            or not isinstance(self.samples, int)
            or not 0 <= self.samples <= 4096
        ):
            raise ConfigError(f"samples = {self.samples!r} is invalid: allowed is an integer in [0, 4096]")
        if not (
            isinstance(self.refine_s, int | float) and math.isfinite(self.refine_s) and self.refine_s >= 0
        ):
            raise ConfigError(f"refine_s = {self.refine_s!r} is invalid: allowed is a number of seconds >= 0")
        if self.weights is not None and not isinstance(self.weights, tuple):
            object.__setattr__(self, "weights", tuple(str(w) for w in self.weights))


class PolicyPlanner:
    """The pretrained generalist network: best of N under the 8 symmetries, then its post-steps."""

    options_class = PolicyOptions
    name = "policy"
    title = "generalist policy"

    def unavailable(self, antenna: str, options: PolicyOptions | None = None) -> str | None:
        if (options is None or options.weights is None) and not has_shipped_weights(antenna):
            return (
                f"the generalist policy has no shipped weights for the {get_antenna(antenna).label}: "
                "train some with mauav train-generalist and pass them with --weights"
            )
        return None

    def label(self, antenna: str, options: PolicyOptions) -> str:
        networks = len(weights_files(antenna, options.weights))
        how = "greedy" if options.samples == 0 else f"best of {SYMMETRIES * options.samples * networks}"
        how += f", {networks} networks" if networks > 1 else ""
        post = (
            (", placed" if options.place else "")
            + (", nudged" if options.nudge else "")
            + (f", refined {options.refine_s:g} s" if options.refine_s > 0 else "")
        )
        return f"{self.title} + {get_antenna(antenna).label} ({how}{post})"

    def plan(self, config: Config, layout: Layout, antenna: str, options: PolicyOptions) -> PlanResult:
        return self.plan_batch(config, [layout], antenna, options)[0]

    def plan_batch(
        self, config: Config, layouts: list[Layout], antenna: str, options: PolicyOptions
    ) -> list[PlanResult]:
        reason = self.unavailable(antenna, options)
        if reason:
            raise PlannerUnavailable(reason)
        planned = plan_layouts(
            config,
            layouts,
            antenna,
            options.samples,
            options.place,
            options.weights,
            options.seed,
            refine_s=options.refine_s,
            refine_passes=options.refine_passes,
            nudge=options.nudge,
        )
        plans = planned.refined or planned.nudged or planned.placed or planned.best
        label = self.label(antenna, options)
        for plan in plans:
            if len(plan.hover_xy_m) > config.mdp.max_steps:
                raise PlannerUnavailable(
                    f"the policy's plan has {len(plan.hover_xy_m)} hover points, more than mdp.max_steps = "
                    f"{config.mdp.max_steps} (raise mdp.max_steps)"
                )
        unflown = [i for i, p in enumerate(plans) if p.summary is None]  # the refined ones are flown
        flown = flown_plans(config, [layouts[i] for i in unflown], antenna, [plans[i] for i in unflown])
        out = list(plans)
        for i, plan in zip(unflown, flown, strict=True):
            out[i] = plan
        return [dataclasses.replace(p, label=label) for p in out]
