"""Stopping criteria (``planners/stop/``): each one's rule, their combination, and the search they bound."""

import math

import numpy as np
import pytest

from mauav.planners.search import TourSearch
from mauav.planners.stop import MaxIterations, MaxRuntime, MultipleCriteria, NoImprovement


def _calls_until_stop(criterion, costs) -> int:
    for n, cost in enumerate(costs):
        if criterion(cost):
            return n
    return len(costs)


def test_max_iterations_counts_rounds_and_has_no_clock():
    stop = MaxIterations(3)
    assert _calls_until_stop(stop, [5.0] * 10) == 3
    assert stop.deadline == math.inf and stop.bounded_by_work
    assert MaxIterations(0)(1.0)
    with pytest.raises(ValueError, match="max_iterations = -1 is invalid"):
        MaxIterations(-1)


def test_no_improvement_restarts_its_count_on_a_better_cost():
    stop = NoImprovement(2)
    # improves at calls 0, 1 and 3; then stale at 4, 5 and stops at the third stale round (call 6)
    assert _calls_until_stop(stop, [9.0, 8.0, 8.0, 7.0, 7.0, 7.0, 7.0, 7.0]) == 6
    assert stop.bounded_by_work


def test_max_runtime_has_a_clock_and_stops_after_it(monkeypatch):
    now = [100.0]
    monkeypatch.setattr("mauav.planners.stop.max_runtime.time.perf_counter", lambda: now[0])
    stop = MaxRuntime(2.0)
    assert stop.deadline == 102.0 and not stop.bounded_by_work
    assert not stop(1.0)
    now[0] = 102.0
    assert stop(1.0)


def test_multiple_criteria_stops_at_the_first_and_calls_every_one():
    rounds, stale = MaxIterations(5), NoImprovement(1)
    both = MultipleCriteria([rounds, stale])
    assert _calls_until_stop(both, [3.0, 3.0, 3.0, 3.0]) == 2  # the stale rule ends it first
    assert rounds.rounds == 3  # called on every round, the stopping one included
    assert both.bounded_by_work and not MultipleCriteria([rounds, MaxRuntime(1.0)]).bounded_by_work


def _tours(stop):
    rng = np.random.default_rng(3)
    bd = rng.uniform(0.0, 200.0, (12, 2))
    return TourSearch(bd, np.zeros(2), 7.17, 200.0, tour_solver="local").run(stop, keep=3)


def test_a_work_bound_gives_the_same_tours_whatever_the_clock(monkeypatch):
    """Under a work bound nothing reads the clock's value: a clock racing ahead (a loaded machine) changes
    no tour. The same clock ends a time-bounded search after its starts."""
    reference = _tours(MaxIterations(6))
    clock = [0.0]

    def racing():
        clock[0] += 50.0
        return clock[0]

    monkeypatch.setattr("mauav.planners.search.time.perf_counter", racing)
    loaded = _tours(MaxIterations(6))
    assert [t.order.tolist() for t in loaded] == [t.order.tolist() for t in reference]
    assert [t.length_m for t in loaded] == [t.length_m for t in reference]
