"""Env.get_state/set_state, pickling, and the render modes (rgb_array frames, the live view)."""

import json
import pickle
import threading
import time
import urllib.request

import numpy as np
import pytest

import vrl


def run(env, rng, n):
    """n decisions of random moves, a new trial after each end; what each step returned."""
    out = []
    for _ in range(n):
        obs, reward, terminated, truncated, info = env.step([rng.uniform(-0.01, 0.01)])
        out.append((obs.tobytes(), reward, terminated, truncated, json.dumps(info, sort_keys=True)))
        if terminated or truncated:
            obs, info = env.reset()
            out.append((obs.tobytes(), json.dumps(info, sort_keys=True)))
    return out


@pytest.mark.parametrize("name", ["sim", "virtual", "real"])
def test_a_state_restores_the_environment_bit_for_bit(name):
    env = vrl.make(name)
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    run(env, rng, 60)  # over several trials on sim: the state holds more than one
    state = env.get_state()
    assert isinstance(state, bytes)
    moves = rng.bit_generator.state
    ahead = run(env, rng, 40)
    env.set_state(state)
    rng.bit_generator.state = moves
    assert run(env, rng, 40) == ahead
    # in another environment of the same config, and through pickle
    other = vrl.make(name)
    other.set_state(state)
    rng.bit_generator.state = moves
    assert run(other, rng, 40) == ahead
    env.set_state(state)
    copy = pickle.loads(pickle.dumps(env))
    rng.bit_generator.state = moves
    assert run(copy, rng, 40) == ahead
    # the copy is an environment of its own
    assert copy.get_state() != env.get_state()


def test_a_state_after_a_trial_ended_needs_a_reset_as_the_original_did():
    env = vrl.make("sim")
    env.reset(seed=1)
    while not any(env.step([0.01])[2:4]):
        pass
    state = env.get_state()
    other = vrl.make("sim")
    other.set_state(state)
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        other.step([0.0])


def test_a_fresh_environment_state_is_its_build():
    env = vrl.make("sim")
    state = env.get_state()
    env.reset(seed=2)
    env.step([0.01])
    env.set_state(state)
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.step([0.0])


def test_bad_states_are_refused_naming_the_problem():
    env = vrl.make("sim")
    env.reset(seed=1)
    env.step([0.005])
    good = env.get_state()
    with pytest.raises(ValueError, match="bytes that get_state"):
        env.set_state("not bytes")
    with pytest.raises(ValueError, match="no 'vrl-env-state 1' header"):
        env.set_state(b"hello\nworld\n")
    with pytest.raises(ValueError, match="truncated or corrupt"):
        env.set_state(good[:-3])
    with pytest.raises(ValueError, match="truncated header"):
        env.set_state(good[:10])
    # another config's state
    longer = vrl.make("sim", set={"pendulum.length_m": 1.0})
    with pytest.raises(ValueError, match="another config"):
        longer.set_state(good)
    # an action outside the action space, written into the calls
    header, _, calls = good.partition(b"\n")
    raw = bytearray(good)
    raw[-8:] = np.float64(5.0).tobytes()
    with pytest.raises(ValueError, match="outside the action space"):
        env.set_state(bytes(raw))
    # the refused states left the environment as it was
    env.set_state(good)
    env.step([0.0])


def test_a_closed_environment_has_no_state():
    env = vrl.make("sim")
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.get_state()
    with pytest.raises(RuntimeError, match="closed"):
        pickle.dumps(env)


def test_rgb_array_frames_show_the_pole_where_it_is():
    env = vrl.make("sim", render_mode="rgb_array")
    assert env.metadata["render_fps"] == 10
    env.reset(seed=3)
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    # the pole's colour, and its top half on the side the pole leans to
    pole = np.all(frame == (230, 150, 30), axis=2)
    assert pole.sum() > 500
    obs = env.step([0.0])[0]
    lean = env.step([0.0])[0][0]
    frame = env.render()
    pole = np.all(frame == (230, 150, 30), axis=2)
    ys, xs = np.nonzero(pole)
    top = xs[ys < np.median(ys)].mean()
    bottom = xs[ys >= np.median(ys)].mean()
    assert np.sign(top - bottom) == np.sign(lean), (top, bottom, lean, obs)
    # without a render mode, nothing is drawn
    assert vrl.make("sim").render() is None
    with pytest.raises(ValueError, match="render_mode must be one of"):
        vrl.make("sim", render_mode="ansi")


def test_rgb_array_frames_follow_the_hand():
    env = vrl.make("sim", render_mode="rgb_array")
    env.reset(seed=3)
    cart = (60, 60, 60)

    def cart_x(frame):
        return np.nonzero(np.all(frame == cart, axis=2))[1].mean()

    before = cart_x(env.render())
    x = 0.0
    for _ in range(3):
        obs, _, terminated, truncated, _ = env.step([0.02])
        x = obs[2]
        if terminated or truncated:
            break
    after = cart_x(env.render())
    assert x > 0.01 and after > before + 2, (x, before, after)


def test_human_mode_serves_the_live_view_paced_to_real_time():
    env = vrl.make("sim", render_mode="human")
    url = env.url
    assert url.startswith("http://127.0.0.1:")
    page = urllib.request.urlopen(url, timeout=10).read()
    assert b"<html" in page
    env.reset(seed=1)
    start = time.monotonic()
    steps = 0
    for _ in range(5):
        _, _, terminated, truncated, _ = env.step([0.0])
        steps += 1
        if terminated or truncated:
            break
    # paced: a decision takes its 0.1 s of wall time at least (the pacer sleeps until it is due)
    assert time.monotonic() - start >= 0.09 * steps
    assert env.render() is None
    env.close()
    env.close()
    assert vrl.make("sim").url is None


def test_a_state_is_refused_while_another_thread_steps():
    env = vrl.make("real", render_mode=None)
    env.reset(seed=1)
    errors = []
    go = threading.Event()

    def stepper():
        go.set()
        try:
            for _ in range(200):
                _, _, terminated, truncated, _ = env.step([0.0])
                if terminated or truncated:
                    env.reset()
        except RuntimeError as e:
            errors.append(str(e))

    t = threading.Thread(target=stepper)
    t.start()
    go.wait(10)
    refused = 0
    while t.is_alive():
        try:
            env.get_state()
        except RuntimeError as e:
            assert "in use by another thread" in str(e)
            refused += 1
    t.join()
    # whichever side found the other busy said so; nothing raced
    assert all("in use by another thread" in e for e in errors)
