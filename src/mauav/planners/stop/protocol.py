"""What every stopping criterion is: a call per round, and a deadline for the inner loops."""

import math
from typing import Protocol


class StoppingCriterion(Protocol):
    """Called once per round with the best cost so far; True ends the search."""

    def __call__(self, best_cost: float) -> bool: ...

    @property
    def deadline(self) -> float:
        """The ``time.perf_counter()`` instant at which the inner loops end too (``inf``: no clock)."""
        ...

    @property
    def bounded_by_work(self) -> bool:
        """True when no clock ends the search: it repeats exactly under any load."""
        ...


class WorkBound:
    """Shared by the criteria without a clock: no deadline, so the search repeats under any load."""

    @property
    def deadline(self) -> float:
        return math.inf

    @property
    def bounded_by_work(self) -> bool:
        return True
