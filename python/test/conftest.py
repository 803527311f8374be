"""Shared fixtures: the built vrl command and model probe, and small learning runs."""

import os
import pathlib
import subprocess

import pytest

import vrl

SOURCE = pathlib.Path(os.environ.get("VRL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
# build/python/vrl/__init__.py -> build/
_BUILD = pathlib.Path(vrl.__file__).resolve().parents[2]


def _tool(var, default):
    path = pathlib.Path(os.environ.get(var, _BUILD / default))
    if not path.exists():
        pytest.fail(f"{path} is not built ({var} names it; ctest sets it)")
    return path


@pytest.fixture(scope="session")
def vrl_bin():
    return _tool("VRL_BIN", "bin/vrl")


@pytest.fixture(scope="session")
def probe():
    return _tool("VRL_MODEL_PROBE", "python/vrl_model_probe")


def run_cli(vrl_bin, *args):
    """`vrl ARGS...`, which must succeed."""
    r = subprocess.run([str(vrl_bin), *map(str, args)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r


@pytest.fixture(scope="session")
def sim_run(tmp_path_factory):
    """A short sim run by vrl.learn, shared by the tests that only read it."""
    out = tmp_path_factory.mktemp("sim") / "run"
    summary = vrl.learn(env="sim", seed=2, max_trials=40, out=out)
    return out, summary
