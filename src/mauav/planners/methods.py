"""The model-based planning methods as planners of the registry (``mauav.planning``).

Each wraps one function of ``planner.py`` behind the :class:`~mauav.planners.base.Planner` interface:
a plan of one layout, flown once in the env; a batch is planned layout by layout (``mauav plan`` runs a
batch's layouts one per core, ``cli/plan_batch.py``).
"""

import dataclasses

from mauav.config import Config
from mauav.env import Layout
from mauav.physics.antennas import get_antenna
from mauav.planners.base import PlannerOptions, PlanResult
from mauav.planners.planner import nearest_neighbour_plan, plan_mission


class _SearchPlanner:
    """Shared by the model-based planners: every antenna, :class:`PlannerOptions`, one layout at a time."""

    options_class = PlannerOptions
    name = ""
    title = ""

    def plan(self, config: Config, layout: Layout, antenna: str, options: PlannerOptions) -> PlanResult:
        raise NotImplementedError

    def plan_batch(
        self, config: Config, layouts: list[Layout], antenna: str, options: PlannerOptions
    ) -> list[PlanResult]:
        return [self.plan(config, layout, antenna, options) for layout in layouts]

    def unavailable(self, antenna: str, options: PlannerOptions) -> str | None:
        return None

    def label(self, antenna: str, options: PlannerOptions) -> str:
        return f"{self.title} + {get_antenna(antenna).label}"


class _MissionPlanner(_SearchPlanner):
    """A method of ``planner.plan_mission`` (``PlannerOptions.method`` is the registered name)."""

    def plan(self, config: Config, layout: Layout, antenna: str, options: PlannerOptions) -> PlanResult:
        options = dataclasses.replace(options, method=self.name)
        plan = plan_mission(config, layout, antenna, options)
        return dataclasses.replace(plan, label=self.label(antenna, options))


class CloseEnoughPlanner(_MissionPlanner):
    """The close-enough planner: the mission-time yardstick."""

    name = "cetsp"
    title = "planner"


class CoverPlanner(_MissionPlanner):
    """The first planner: the fewest hover points (``cover.py``), then a tour through them."""

    name = "cover"
    title = "cover planner"


class NearestNeighbourPlanner(_SearchPlanner):
    """The baseline: fly over the nearest unread BD, repeat (no search: the options are not used)."""

    name = "nearest"
    title = "nearest neighbour"

    def plan(self, config: Config, layout: Layout, antenna: str, options: PlannerOptions) -> PlanResult:
        plan = nearest_neighbour_plan(config, layout, antenna)
        return dataclasses.replace(plan, label=self.label(antenna, options))
