"""The shared block's wake-up of the host: :func:`arrive` counts atomically and wakes the
one waiting on the count when the count reaches N (that it wakes it only then is
tests/nodes/test_hosts.py's count of the host's sleeps per round)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from formation_ctrl.nodes.shared import ARRIVED, Layout, SharedBlock, arrive, futex_wait
from formation_ctrl.nodes.shared import available as shared_available

pytestmark = pytest.mark.skipif(
    not shared_available(), reason="the shared transport runs on Linux x86-64 only"
)


def _waiter(block: SharedBlock, n: int, woken: list[int]) -> threading.Thread:
    """A thread that sleeps on the arrivals word (as the host does) until it reaches n,
    keeping the count it saw at each return."""

    def wait() -> None:
        while True:
            arrived = int(block.control[ARRIVED])
            if arrived >= n:
                return
            futex_wait(block.arrived_address, arrived, 30.0)
            woken.append(int(block.control[ARRIVED]))

    thread = threading.Thread(target=wait, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize("n", [1, 4, 10])
def test_arrive_counts_every_worker_and_the_last_wakes_the_host(n):
    block = SharedBlock.create(Layout.for_team(n))
    try:
        woken: list[int] = []
        thread = _waiter(block, n, woken)
        for k in range(n - 1):
            arrive(block.arrived_address, block.spare_address, n)
            assert int(block.control[ARRIVED]) == k + 1
        thread.join(0.2)
        assert thread.is_alive()  # the count is short of n: it sleeps on
        arrive(block.arrived_address, block.spare_address, n)
        thread.join(10.0)  # woken by the last arrival (30 s else)
        assert not thread.is_alive()
        assert int(block.control[ARRIVED]) == n
    finally:
        block.close()


def test_an_arrival_past_n_wakes_too_so_a_late_count_never_strands_the_host():
    """A worker's count of the round before may land after the host reset the word: the
    count is then one ahead, and the arrival that completes the round (its old value
    >= N - 1) still wakes the host."""
    n = 3
    block = SharedBlock.create(Layout.for_team(n))
    try:
        block.control[ARRIVED] = n  # already "complete" by a late count
        arrive(block.arrived_address, block.spare_address, n)
        assert int(block.control[ARRIVED]) == n + 1
        block.control[ARRIVED] = 0
        woken: list[int] = []
        thread = _waiter(block, n + 1, woken)  # sleeps until the count is n + 1
        for _ in range(n + 1):
            arrive(block.arrived_address, block.spare_address, n)
        thread.join(10.0)
        assert not thread.is_alive()
        assert np.all(np.array(woken) >= n)
    finally:
        block.close()
