"""Gymnasium's own env checker, where the gymnasium package is installed (it is not in Debian)."""

import pytest

import vrl

gym = pytest.importorskip("gymnasium", reason="gymnasium is not installed; test_env.py checks the contract without it")
from gymnasium.utils.env_checker import check_env  # noqa: E402


@pytest.mark.parametrize("name", ["sim", "virtual", "real"])
def test_env_checker(name):
    env = vrl.make(name)
    assert isinstance(env, gym.Env)
    assert isinstance(env.observation_space, gym.spaces.Box)
    check_env(env, skip_render_check=True)
