"""Stop when any of several criteria does (e.g. a work bound with a wall-time cap)."""

from collections.abc import Sequence

from mauav.planners.stop.protocol import StoppingCriterion


class MultipleCriteria:
    """Stop when any of ``criteria`` says so; every criterion sees every round."""

    def __init__(self, criteria: Sequence[StoppingCriterion]) -> None:
        if not criteria:
            raise ValueError("MultipleCriteria needs at least one criterion")
        self.criteria = tuple(criteria)

    def __call__(self, best_cost: float) -> bool:
        return any([criterion(best_cost) for criterion in self.criteria])  # a list: every one is called

    @property
    def deadline(self) -> float:
        return min(criterion.deadline for criterion in self.criteria)

    @property
    def bounded_by_work(self) -> bool:
        return all(criterion.bounded_by_work for criterion in self.criteria)
