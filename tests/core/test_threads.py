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


def test_the_at_fork_handler_drops_the_pool_and_switches_to_python_threads(monkeypatch):
    # what the handler does in a forked child, checked in this process (state restored afterwards)
    before = threads.get_num_threads()
    try:
        threads.set_num_threads(2)
        stale = object()  # stands for the parent's pool, whose threads a child does not have
        monkeypatch.setattr(threads, "_pool", stale)
        monkeypatch.setattr(threads, "_forked_child", False)
        monkeypatch.setattr(threads, "_pool_lock", threads._pool_lock)
        threads._forget_pool_in_child()
        assert threads._pool is None and threads._forked_child is True
        # the split now goes to Python threads, never to the native (numba) wrapper
        out = threads.run_kernel(lambda tag, first, last: (first, last), lambda n, tag: "native", 10, 2, "x")
        assert out == [(0, 5), (5, 10)]
        assert threads._pool is not None and threads._pool is not stale
        threads._pool.shutdown(wait=True)
    finally:
        monkeypatch.undo()
        threads.set_num_threads(before)


def test_a_forked_child_rebuilds_the_worker_pool():
    # the parent's pool threads do not survive fork(); a child that reused the parent's pool object
    # would wait forever on work nobody runs, and numba's OpenMP threads abort a forked child, so
    # there the kernels' blocks go to Python threads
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
