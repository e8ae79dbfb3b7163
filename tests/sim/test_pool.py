"""rynn.sim.pool: the one worker pool of evaluation and recording (ordered results, a dead worker costs only the
item that kills it twice)."""

from __future__ import annotations

import pytest
from fixtures.pool_runners import SquareOrDie  # spawned workers import it too

from rynn.sim.pool import ordered_map


@pytest.mark.parametrize("per_worker, max_pending", [(1, None), (2, 4)])
def test_results_come_back_in_item_order_though_the_first_is_slowest(per_worker, max_pending):
    out = list(ordered_map(list(range(7)), SquareOrDie(slow=1.0), 2, on_death=lambda i: None,
                           per_worker=per_worker, max_pending=max_pending))
    assert out == [i * i for i in range(7)]


def test_a_dying_worker_costs_only_the_item_that_kills_it():
    died = []
    out = list(ordered_map(list(range(8)), SquareOrDie(deadly=(2, 5)), 2,
                           on_death=lambda i: died.append(i) or -1, per_worker=2, max_pending=4))
    assert out == [0, 1, -1, 9, 16, -1, 36, 49]
    assert died == [2, 5]


def test_bad_sizes_are_named():
    with pytest.raises(ValueError, match="workers >= 1"):
        list(ordered_map([1], SquareOrDie(), 0, on_death=lambda i: None))
