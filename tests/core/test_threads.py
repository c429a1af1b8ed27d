"""The worker threads of big kernel calls: blocks, thread count, and fork safety."""

from __future__ import annotations

import multiprocessing
import threading

import numpy as np
import pytest

import depp_envs
from depp_envs.core import threads
from depp_envs.core.random import CopyStreams


def test_run_in_blocks_covers_every_item_once_in_order():
    before = threads.get_num_threads()
    try:
        threads.set_num_threads(3)
        seen: list[tuple[int, int, str]] = []

        def record(tag, first, last):
            seen.append((first, last, threading.current_thread().name))
            return last - first

        assert threads.blocks_for(10, 4) == 3 and threads.blocks_for(3, 4) == 1
        assert threads.run_in_blocks(record, 10, 3, "x") == [3, 3, 4]  # block results in block order
        assert sorted((a, b) for a, b, _ in seen) == [(0, 3), (3, 6), (6, 10)]
        assert {name for a, _, name in seen if a == 0} == {threading.current_thread().name}  # block 0 in the caller
        assert threads.run_in_blocks(record, 5, 1, "x") == [5]
    finally:
        threads.set_num_threads(before)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_set_num_threads_refuses_bad_values(bad):
    with pytest.raises(ValueError, match="threads must be an int >= 1"):
        threads.set_num_threads(bad)


def _child(queue):
    streams = CopyStreams(300, block=64)  # refills of 300 copies use the worker pool
    streams.seed(list(range(300)))
    drawn = np.concatenate([streams.uniform(7).copy() for _ in range(20)], axis=1)
    ok = bool(np.array_equal(drawn[5], np.random.default_rng(5).random(140)))
    env = depp_envs.make_batched("depp/DiscretePP-v0", 300, copy_outputs=False)  # split kernels in the child
    step = env.reset(seed=0)
    for _ in range(3):
        step = env.step(np.argmax(step.avail_actions, axis=-1))
    queue.put(ok and threads._forked_child)


def test_a_forked_child_rebuilds_the_worker_pool():
    # the parent's pool threads do not survive fork(); a child that reused the parent's pool object
    # would wait forever on work nobody runs, and numba's OpenMP threads abort a forked child, so
    # there the kernels' blocks go to Python threads
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork on this platform")
    before = threads.get_num_threads()
    try:
        threads.set_num_threads(2)
        parent = CopyStreams(300, block=64)
        parent.seed(list(range(300)))
        for _ in range(20):
            parent.uniform(7)  # the parent's pool now has live threads
        env = depp_envs.make_batched("depp/DiscretePP-v0", 300, copy_outputs=False)
        step = env.reset(seed=0)
        for _ in range(3):  # and the parent has used the split kernels (numba's threads)
            step = env.step(np.argmax(step.avail_actions, axis=-1))
        context = multiprocessing.get_context("fork")
        queue = context.Queue()
        child = context.Process(target=_child, args=(queue,))
        child.start()
        child.join(60)
        alive = child.is_alive()
        if alive:
            child.kill()
        assert not alive and child.exitcode == 0
        assert queue.get(timeout=5) is True
    finally:
        threads.set_num_threads(before)
