"""Model-based planners and the lower bound: the yardsticks of the learned agents."""

from mauav.planners.bound import LowerBound, lower_bound
from mauav.planners.planner import (
    PlannerOptions,
    PlanResult,
    nearest_neighbour_plan,
    plan_actions,
    plan_mission,
    refine_plan,
)

__all__ = [
    "LowerBound",
    "PlanResult",
    "PlannerOptions",
    "lower_bound",
    "nearest_neighbour_plan",
    "plan_actions",
    "plan_mission",
    "refine_plan",
]
