"""Gymnasium's own tools on vrl's environments, where the gymnasium package is installed (the
venv of scripts/setup.sh has python/requirements.txt's; python/test/pip_test.sh the newest)."""

import pickle

import numpy as np
import pytest

import vrl

gym = pytest.importorskip("gymnasium", reason="gymnasium is not installed; test_env.py checks the contract without it")
from gymnasium.utils.env_checker import check_env  # noqa: E402


@pytest.mark.parametrize("gid,name", sorted(vrl.GYMNASIUM_IDS.items()))
def test_env_checker(gid, name):
    env = gym.make(gid)
    assert env.spec.id == gid and env.unwrapped.name == name
    assert isinstance(env.unwrapped, gym.Env)
    assert isinstance(env.observation_space, gym.spaces.Box)
    # the render modes too: the checker makes each from the spec
    check_env(env.unwrapped)


def test_made_directly_it_passes_the_checker_too():
    check_env(vrl.make("real"), skip_render_check=True)


def test_gymnasium_make_passes_vrl_options():
    env = gym.make("vrl/Sim-v0", set={"run.success_steps": 10}, render_mode="rgb_array")
    env.reset(seed=1)
    assert env.render().shape == (400, 600, 3)
    ends = [env.step([0.0])[2:4] for _ in range(2)]
    assert ends[-1] == (False, True)  # the time limit of 10 control steps: two decisions


def test_the_copies_of_a_vector_environment_differ():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("vrl/Sim-v0") for _ in range(4)])
    obs, info = envs.reset()
    assert len({o.tobytes() for o in obs}) == 4
    envs.close()
    # seeded, as gymnasium seeds them (seed, seed + 1, ...): reproducible
    a = gym.vector.SyncVectorEnv([lambda: gym.make("vrl/Sim-v0") for _ in range(2)])
    b = gym.vector.SyncVectorEnv([lambda: gym.make("vrl/Sim-v0") for _ in range(2)])
    assert np.array_equal(a.reset(seed=5)[0], b.reset(seed=5)[0])


def test_a_made_environment_pickles():
    env = gym.make("vrl/Virtual-v0")
    env.reset(seed=2)
    env.step([0.0])
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    assert np.array_equal(copy.step([0.001])[0], env.step([0.001])[0])
