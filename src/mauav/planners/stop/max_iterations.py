"""Stop after a number of rounds: a bound by work, the same under any load."""

from mauav.planners.stop.protocol import WorkBound


class MaxIterations(WorkBound):
    """Stop once ``max_iterations`` rounds have run (0: before the first)."""

    def __init__(self, max_iterations: int) -> None:
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, int) or max_iterations < 0:
            raise ValueError(f"max_iterations = {max_iterations!r} is invalid: allowed is an integer >= 0")
        self.max_iterations = max_iterations
        self.rounds = 0

    def __call__(self, best_cost: float) -> bool:
        if self.rounds >= self.max_iterations:
            return True
        self.rounds += 1
        return False
