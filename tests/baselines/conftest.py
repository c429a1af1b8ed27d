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


@pytest.fixture
def one_line_error(capsys):
    """``one_line_error(argv) -> stderr``: runs ``depp argv`` and checks that it fails as a user's
    mistake should: exit status 2 and one line ``depp: error: ...`` on stderr, no traceback."""
    from baselines.cli import main

    def run(argv: list[str]) -> str:
        capsys.readouterr()
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("depp: error: ") and err.count("\n") == 1, err
        return err

    return run
