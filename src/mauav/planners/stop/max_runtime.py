"""Stop after a wall time: a bound by the clock (more time, better plans; the result depends on the load)."""

import math
import time


class MaxRuntime:
    """Stop once ``max_runtime_s`` [s] have passed since the first call (or the first look at ``deadline``)."""

    def __init__(self, max_runtime_s: float) -> None:
        if isinstance(max_runtime_s, bool) or not (
            isinstance(max_runtime_s, int | float) and math.isfinite(max_runtime_s) and max_runtime_s >= 0
        ):
            raise ValueError(
                f"max_runtime_s = {max_runtime_s!r} is invalid: allowed is a number of seconds >= 0"
            )
        self.max_runtime_s = float(max_runtime_s)
        self._start: float | None = None

    @property
    def deadline(self) -> float:
        if self._start is None:
            self._start = time.perf_counter()
        return self._start + self.max_runtime_s

    def __call__(self, best_cost: float) -> bool:
        return time.perf_counter() >= self.deadline

    @property
    def bounded_by_work(self) -> bool:
        return False
