"""Stopping criteria of the planners' searches, one per module, combinable (after PyVRP's ``pyvrp.stop``).

A criterion is called once per round of a search with the best cost so far
and answers whether to stop; its ``deadline`` (a ``time.perf_counter()``
instant, ``inf`` for a criterion without a clock) also ends the inner loops
of a round. A criterion without a clock (:class:`MaxIterations`,
:class:`NoImprovement`) bounds the search by work: the same input then gives
the same plan under any load. :class:`MaxRuntime` bounds
it by the clock (more time, better plans, but a plan that depends on the
load). :class:`MultipleCriteria` stops when any of its criteria does.
"""

from mauav.planners.stop.max_iterations import MaxIterations
from mauav.planners.stop.max_runtime import MaxRuntime
from mauav.planners.stop.multiple_criteria import MultipleCriteria
from mauav.planners.stop.no_improvement import NoImprovement
from mauav.planners.stop.protocol import StoppingCriterion

__all__ = ["MaxIterations", "MaxRuntime", "MultipleCriteria", "NoImprovement", "StoppingCriterion"]
