"""Every Python snippet of the README runs on its own, in a fresh interpreter, as a reader pastes it."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
SNIPPETS = re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.S | re.M)
#: modules of optional extras: a snippet importing one is skipped where the extra is not installed
OPTIONAL = ("torchrl", "ray.rllib")


def _label(code: str) -> str:
    """The first library a snippet imports besides our own packages and numpy (``-k ray`` selects RLlib's)."""
    names = [m.split(".")[0] for m in re.findall(r"^(?:from|import) ([\w.]+)", code, flags=re.M)]
    return next((n for n in names if n not in ("depp_envs", "matrix_games", "numpy")), names[0] if names else "snippet")


def test_the_readme_has_its_snippets():
    # PettingZoo, Gymnasium, SB3, TorchRL, RLlib, the batched core, the algorithms at least
    assert len(SNIPPETS) >= 7


@pytest.mark.parametrize("code", SNIPPETS, ids=[f"{i}-{_label(c)}" for i, c in enumerate(SNIPPETS)])
def test_readme_snippet_runs_on_its_own(code, tmp_path):
    for module in OPTIONAL:
        if re.search(rf"^\s*(?:from|import) {re.escape(module)}\b", code, flags=re.M):
            try:  # installed and importable (ray[tune] alone ships ray.rllib without its dependencies)
                importlib.import_module(module)
            except ImportError as error:
                pytest.skip(f"needs {module}, an optional extra ({error})")
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "OMP_NUM_THREADS": "1"}
    # in a folder of its own, so files it writes (model zips) land there
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"README snippet failed:\n{code}\n--- stderr ---\n{result.stderr[-3000:]}"
