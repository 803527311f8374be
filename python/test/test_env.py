"""vrl.make: the Gymnasium API contract, checked without the gymnasium package."""

import numpy as np
import pytest

import vrl

STATE_KEYS = {"x_command_m", "x_measured_m", "t_s"}


def check_contract(env, seed):
    """What gymnasium's env checker asks of reset and step, in plain asserts."""
    for space in (env.observation_space, env.action_space):
        assert isinstance(space.shape, tuple)
        assert space.low.shape == space.shape and space.high.shape == space.shape
        assert space.dtype == np.float64
    obs, info = env.reset(seed=seed)
    assert isinstance(obs, np.ndarray) and obs.shape == (4,) and obs.dtype == np.float64
    assert obs in env.observation_space
    assert isinstance(info, dict) and STATE_KEYS <= info.keys()
    env.action_space.seed(seed)
    action = env.action_space.sample()
    assert action in env.action_space
    obs2, reward, terminated, truncated, info2 = env.step(action)
    assert isinstance(obs2, np.ndarray) and obs2.shape == (4,) and obs2.dtype == np.float64
    assert obs2 in env.observation_space
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert isinstance(info2, dict) and STATE_KEYS | {"control_steps"} <= info2.keys()
    # the same seed and action give the same step, bit for bit
    again, _ = env.reset(seed=seed)
    assert np.array_equal(again, obs)
    step2 = env.step(action)
    assert np.array_equal(step2[0], obs2) and step2[1:4] == (reward, terminated, truncated)
    assert step2[4] == info2
    return obs, obs2, info2


@pytest.mark.parametrize("name", ["sim", "virtual", "real"])
def test_contract(name):
    env = vrl.make(name)
    obs, obs2, info = check_contract(env, seed=7)
    assert env.action_space.low.tolist() == [-0.02] and env.action_space.high.tolist() == [0.02]
    # the hand follows the command: exactly for the ideal robot, within a few mm for the servo
    assert abs(info["x_measured_m"] - info["x_command_m"]) < (1e-12 if name == "sim" else 5e-3)
    if name == "sim":
        assert info["x_command_m"] == obs2[2]
    assert info["control_steps"] == 5 and info["t_s"] == pytest.approx(0.1)
    env.close()
    env.close()  # twice is fine
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()


def test_seeding():
    env = vrl.make("sim")
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=4)
    c, _ = env.reset(seed=3)
    assert not np.array_equal(a, b) and np.array_equal(a, c)
    # an unseeded reset continues the stream: a new initial angle, the same after the same seed
    d, _ = env.reset()
    env.reset(seed=3)
    e, _ = env.reset()
    assert not np.array_equal(c, d) and np.array_equal(d, e)
    # a first reset without a seed draws one from fresh entropy, as Gymnasium's do: two copies
    # differ (a vector environment's would otherwise stay clones), and info says which seed
    f, f_info = vrl.make("sim").reset()
    g, g_info = vrl.make("sim").reset()
    assert f_info["seed"] != g_info["seed"] and not np.array_equal(f, g)
    h, _ = vrl.make("sim").reset(seed=f_info["seed"])
    assert np.array_equal(f, h)
    # theta ~ N(0, 1 deg), everything else at rest
    assert a[1:].tolist() == [0.0, 0.0, 0.0] and 0 < abs(a[0]) < np.radians(5)


def test_real_reset_restarts_sensor_noise():
    env = vrl.make("real")
    a = [env.reset(seed=5)[0], env.step([0.01])[0]]
    env.reset(seed=6)
    b = [env.reset(seed=5)[0], env.step([0.01])[0]]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_terminated_is_the_failure_region():
    env = vrl.make("sim")
    env.reset(seed=1)
    # the hand driven one way leaves |x| <= 0.15 m (or the pole falls): a failure
    for n in range(1, 200):
        obs, reward, terminated, truncated, info = env.step(np.array([0.02]))
        if terminated:
            break
        assert reward == 0.0 and not truncated
    assert terminated and not truncated and reward == -1.0
    assert abs(obs[2]) > 0.15 or abs(obs[0]) > np.radians(12)
    assert info["control_steps"] <= 5
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0])


def test_truncated_is_the_success_time_limit():
    # an upright pole that is not moved never fails: the trial ends at run.success_steps
    env = vrl.make("sim", set={"task.theta0_std_deg": 0.0, "run.success_steps": 23})
    obs, _ = env.reset(seed=1)
    assert obs.tolist() == [0.0, 0.0, 0.0, 0.0]
    ends = [env.step(0.0)[2:4] for _ in range(5)]  # 5 decisions of 5 control steps
    assert ends == [(False, False)] * 4 + [(False, True)]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0.0)


def test_actions_as_numbers_and_arrays():
    env = vrl.make("sim", set={"task.theta0_std_deg": 0.0})
    outs = []
    for a in (0.01, np.float32(0.01), [0.01], np.array([0.01]), np.array(0.01), np.array([0.01], np.float32)):
        env.reset(seed=1)
        outs.append(env.step(a)[0])
    # a float32 0.01 is another number than the float64 one; each is taken as given
    assert np.array_equal(outs[0], outs[2]) and np.array_equal(outs[0], outs[3]) and np.array_equal(outs[0], outs[4])
    assert np.array_equal(outs[1], outs[5])


def test_box_without_gymnasium():
    box = vrl.Box([-1.0], [2.0], (1,))
    box.seed(0)
    xs = [box.sample() for _ in range(100)]
    assert all(x in box and x.shape == (1,) and x.dtype == np.float64 for x in xs)
    assert np.array([3.0]) not in box and np.array([0.0, 0.0]) not in box


@pytest.mark.parametrize("name", ["sim", "real"])
def test_reset_seed_is_the_first_trial_of_vrl_learn(tmp_path, vrl_bin, name):
    # a fresh learner's first trial moves nothing (V = 0, so sigma = 0 and u = 0): stepping
    # u = 0 from reset(seed=s) must retrace trial 1 of `vrl learn --seed s`, sensor noise and all
    from conftest import run_cli
    run_cli(vrl_bin, "learn", "--env", name, "--seed", 11, "--max-trials", 1, "--quiet", "--out", tmp_path)
    steps = int((tmp_path / "trials.csv").read_text().splitlines()[1].split(",")[1])
    trace = (tmp_path / "trace.csv").read_text().splitlines()[1:]
    env = vrl.make(name)
    env.reset(seed=11)
    rows, total, terminated = [], 0, False
    while not terminated:
        obs, _, terminated, truncated, info = env.step(0.0)
        assert not truncated
        total += info["control_steps"]
        rows.append((total, f"{info['t_s']:.2f},{info['x_command_m']:.6f},{info['x_measured_m']:.6f},"
                            f"{obs[0] * 180.0 / np.pi:.5f}"))
    assert total == steps > 10
    # the trace's rows at the end of each decision, and the failing one
    assert [trace[n - 1] for n, _ in rows] == [r for _, r in rows]
