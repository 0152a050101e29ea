"""Stop after a number of rounds without a better cost: a bound by work that adapts to the instance."""

import math

from mauav.planners.stop.protocol import WorkBound


class NoImprovement(WorkBound):
    """Stop once ``max_rounds`` rounds in a row have not lowered the best cost (by more than ``tolerance``)."""

    def __init__(self, max_rounds: int, tolerance: float = 1e-9) -> None:
        if isinstance(max_rounds, bool) or not isinstance(max_rounds, int) or max_rounds < 1:
            raise ValueError(f"max_rounds = {max_rounds!r} is invalid: allowed is an integer >= 1")
        self.max_rounds = max_rounds
        self.tolerance = float(tolerance)
        self.best = math.inf
        self.stale = 0

    def __call__(self, best_cost: float) -> bool:
        if best_cost < self.best - self.tolerance:
            self.best, self.stale = float(best_cost), 0
        else:
            self.stale += 1
        return self.stale > self.max_rounds
