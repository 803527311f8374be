"""vrl.Model: V(s) and the mean action u(s), bit for bit the C++ learner's."""

import subprocess

import numpy as np
import pytest

import vrl


def learner_outputs(probe, model, config, states):
    """V and u from one decision of the C++ ActorCritic with exploration off (model_probe.cpp)."""
    text = "".join(" ".join(float(x).hex() for x in s) + "\n" for s in states)
    r = subprocess.run([str(probe), str(model), str(config)], input=text, capture_output=True,
                       text=True, timeout=60, check=True)
    pairs = [line.split() for line in r.stdout.splitlines()]
    assert len(pairs) == len(states)
    return (np.array([float.fromhex(v) for v, _ in pairs]), np.array([float.fromhex(u) for _, u in pairs]))


def states_near(rng, n):
    # inside the failure region, around it, and far from every unit
    scale = np.array([0.2, 1.0, 0.15, 0.5])
    s = rng.normal(size=(n, 4)) * scale
    s[: n // 10] *= 50
    return s


def assert_bits(a, b):
    assert a.dtype == b.dtype == np.float64 and a.shape == b.shape
    assert a.view(np.uint64).tolist() == b.view(np.uint64).tolist()


def test_value_and_action_bit_for_bit(sim_run, probe):
    out, summary = sim_run
    model = vrl.Model.load(out / "model.vrlm", config=out / "config.toml")
    assert model.units == summary["units_critic"] > 10
    states = states_near(np.random.default_rng(1), 500)
    v, u = learner_outputs(probe, out / "model.vrlm", out / "config.toml", states)
    assert_bits(model.value(states), v)
    assert_bits(model.action(states), u)
    # the values are not trivial: the critic has learned something, the actor moves both ways
    assert np.ptp(v) > 0.01 and (u > 0).any() and (u < 0).any()
    assert np.all(np.abs(u) <= 0.02)


def test_action_follows_the_learner_config(tmp_path, probe):
    # another squash and a bias: Model.action applies the config it is given
    over = {"learner.sigmoid": "atan", "learner.u_bias_m": 0.001}
    vrl.learn(env="sim", seed=4, max_trials=25, set=over, out=tmp_path / "r")
    cfg = tmp_path / "r" / "config.toml"
    states = states_near(np.random.default_rng(2), 200)
    v, u = learner_outputs(probe, tmp_path / "r" / "model.vrlm", cfg, states)
    model = vrl.Model.load(tmp_path / "r" / "model.vrlm", config=cfg)
    assert_bits(model.value(states), v)
    assert_bits(model.action(states), u)
    # with the built-in config the same model's actions differ (tanh, no bias); V does not
    default = vrl.Model.load(tmp_path / "r" / "model.vrlm")
    assert_bits(default.value(states), v)
    assert not np.array_equal(default.action(states), u)


def test_inputs_are_read_as_given(sim_run):
    out, _ = sim_run
    model = vrl.Model.load(out / "model.vrlm")
    s = states_near(np.random.default_rng(3), 50)
    v = model.value(s)
    # Fortran order, a strided view, float32 input converted, a list of lists
    assert_bits(model.value(np.asfortranarray(s)), v)
    assert_bits(model.value(np.repeat(s, 2, axis=0)[::2]), v)
    assert_bits(model.value(s.tolist()), v)
    s32 = s.astype(np.float32)
    assert_bits(model.value(s32), model.value(s32.astype(np.float64)))
    assert model.value(np.empty((0, 4))).shape == (0,)
    # one state of shape (4,) gives a float, the same bits as its (1, 4) row
    one = model.value(s[0])
    assert isinstance(one, float) and one == v[0]
    assert model.action(list(s[0])) == model.action(s[:1])[0]


def test_model_arrays_and_header(sim_run):
    out, summary = sim_run
    model = vrl.Model.load(out / "model.vrlm")
    k = model.units
    assert model.centres.shape == (k, 4)
    assert model.critic_weights.shape == model.actor_weights.shape == (k,)
    assert model.mu == (50.0, 10.0, 50.0, 20.0)
    prov = model.header["provenance"]
    assert prov["env"] == "sim" and prov["trials"] == summary["trials"]


@pytest.mark.parametrize("bad, message", [
    (np.zeros(5), r"states must be an \(N, 4\) array .* got shape \(5,\)"),
    (np.zeros((3, 5)), r"got shape \(3, 5\)"),
    ([[0, 0, np.nan, 0]], r"states\[0, 2\] is not finite \(nan\)"),
    ([[0, 0, 0, 1e300]], r"states\[0, 3\] = 1e\+300 is too far out for the basis"),
    ("abc", r"states must be an \(N, 4\) array"),
])
def test_bad_states(sim_run, bad, message):
    model = vrl.Model.load(sim_run[0] / "model.vrlm")
    with pytest.raises(ValueError, match=message):
        model.value(bad)
    with pytest.raises(ValueError, match=message):
        model.action(bad)


def test_a_linear_learners_model(tmp_path):
    s = vrl.learn(env="sim", seed=1, max_trials=200, learner="linear", out=tmp_path / "lin")
    assert s["reached"] and s["units_critic"] == 0
    model = vrl.Model.load(tmp_path / "lin" / "model.vrlm")
    assert model.kind == "linear" and model.units == 0
    assert model.header["learner"] == "linear" and model.header["settled"] is True
    k = model.gains
    assert k.shape == (4,) and np.all(np.isfinite(k)) and np.any(k != 0)
    # its action is the clipped feedback of the normalised state, u_max 0.02 m
    mu = np.array([50.0, 10.0, 50.0, 20.0])
    states = states_near(np.random.default_rng(2), 50)
    expect = 0.02 * np.clip((states * mu) @ k, -1.0, 1.0)
    assert np.allclose(model.action(states), expect, rtol=0, atol=1e-15)
    assert model.action(states[0]) == model.action(states[:1])[0]
    with pytest.raises(ValueError, match="is a 'linear' learner's, which has no critic"):
        model.value(states)
    # the actor-critic's files say what they are too
    ac = vrl.learn(env="sim", seed=1, max_trials=2, out=tmp_path / "ac")
    assert vrl.Model.load(tmp_path / "ac" / "model.vrlm").kind == "actor_critic" and ac["trials"] == 2
    with pytest.raises(ValueError, match="run.learner must be one of"):
        vrl.learn(env="sim", learner="sac", out=tmp_path / "bad")


def test_a_model_based_learners_model(tmp_path):
    s = vrl.learn(env="sim", seed=2, max_trials=60, learner="lqr", out=tmp_path / "lqr")
    assert s["reached"]
    model = vrl.Model.load(tmp_path / "lqr" / "model.vrlm")
    assert model.kind == "lqr" and model.header["fitted"] and model.header["transitions"] > 20
    states = states_near(np.random.default_rng(3), 20)
    mu = np.array([50.0, 10.0, 50.0, 20.0])
    assert np.allclose(model.action(states), 0.02 * np.clip(-(states * mu) @ model.gains, -1.0, 1.0), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="is a 'lqr' learner's, which has no critic"):
        model.value(states[0])
