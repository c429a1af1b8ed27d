"""Shared fixtures of the baselines tests."""

from __future__ import annotations

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_thread():
    """Every baselines test runs torch on one thread (stable timings of the shared 2-core CI box,
    no oversubscription with the envs' threads), and gets the previous setting back afterwards."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
