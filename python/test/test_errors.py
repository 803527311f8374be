"""Bad input raises ValueError (a value, a config, a model file's content) or OSError (files and
folders) with vrl's message, and never takes the interpreter down."""

import math
import subprocess
import sys

import numpy as np
import pytest

import vrl
from conftest import SOURCE

DATA = SOURCE / "apps" / "cli" / "test" / "data"


@pytest.mark.parametrize("kwargs, error, message", [
    ({"env": "bogus"}, ValueError, r'config: run.env must be "sim", "virtual" or "real" \(got "bogus"\)'),
    ({"env": 3}, ValueError, r"env must be"),
    ({"env": "sim", "set": ["learner.lambda=2"]}, ValueError, r"learner.lambda must be in \[0, 1\] \(got 2\)"),
    ({"env": "sim", "set": {"learner.gama": 0.9}}, ValueError, r"unknown key\(s\): learner.gama"),
    ({"env": "sim", "set": "oops"}, ValueError, r"--set 'oops': expected key=value"),
    ({"env": "sim", "set": {"run.max_trials": "many"}}, ValueError, r"key 'run.max_trials' must be an integer, got a string"),
    ({"env": "sim", "set": {"learner.gamma": math.nan}}, ValueError, r"key 'learner.gamma' must be finite"),
    ({"env": "sim", "config": DATA / "malformed.toml"}, ValueError, r"malformed.toml:2:[0-9]+: malformed TOML"),
    ({"env": "sim", "config": DATA / "absent.toml"}, OSError, r"config file '.*absent.toml' does not exist"),
    ({"env": "sim", "config": "/tmp"}, OSError, r"config file '/tmp' is a folder, not a config file"),
    ({"env": "sim", "config": "/dev/zero"}, OSError, r"config file '/dev/zero' is a character device, not a regular file"),
    ({"env": "real", "set": {"timing.physics_dt_s": 0.003}}, ValueError, r"timing"),
])
def test_make_errors(kwargs, error, message):
    with pytest.raises(error, match=message) as e:
        vrl.make(**kwargs)
    assert not (error is ValueError and isinstance(e.value, OSError))


@pytest.mark.parametrize("action, message", [
    ([0.01, 0.02], r"action must be a number or an array of shape \(1,\) .* got shape \(2,\)"),
    (np.zeros((1, 1)), r"got shape \(1, 1\)"),
    ("left", r"got str"),
    (None, r"got NoneType"),
    (math.nan, r"action u must be finite \(got nan\)"),
    ([math.inf], r"action u must be finite \(got inf\)"),
    (0.5, r"action u = 0.5 m is outside the action space \[-0.02, 0.02\]"),
    (10**400, r"action u is too large for a double"),
])
@pytest.mark.parametrize("name", ["sim", "real"])
def test_bad_actions(name, action, message):
    env = vrl.make(name)
    env.reset(seed=1)
    with pytest.raises(ValueError, match=message):
        env.step(action)
    env.step(0.0)  # the trial goes on: a refused action is not taken


def test_call_order_and_seeds():
    env = vrl.make("sim")
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.step(0.0)
    with pytest.raises(ValueError, match=r"seed must be in \[0, 9223372036854775807\] \(got -1\)"):
        env.reset(seed=-1)
    with pytest.raises(ValueError, match=r"seed must be in .* \(got 9223372036854775808\)"):
        env.reset(seed=2**63)
    with pytest.raises(ValueError, match="seed must be a whole number"):
        env.reset(seed=1.5)
    with pytest.raises(ValueError, match="reset options are not supported"):
        env.reset(options={"theta": 1})


def test_model_file_errors(tmp_path, sim_run):
    good = (sim_run[0] / "model.vrlm").read_bytes()
    (tmp_path / "cut.vrlm").write_bytes(good[:-9])
    (tmp_path / "junk.vrlm").write_bytes(b"hello world, not a model")
    flipped = bytearray(good)
    flipped[-20] ^= 1
    (tmp_path / "flip.vrlm").write_bytes(bytes(flipped))
    cases = [
        ("cut.vrlm", ValueError, r"model file '.*cut.vrlm': truncated: \d+ units need \d+ bytes"),
        ("junk.vrlm", ValueError, r"not a vrl model file \(bad magic\)"),
        ("flip.vrlm", ValueError, r"corrupted: checksum mismatch"),
        ("absent.vrlm", OSError, r"model file '.*absent.vrlm': cannot open"),
        ("", OSError, r"is a folder, not a model file"),
    ]
    for name, error, message in cases:
        with pytest.raises(error, match=message):
            vrl.Model.load(tmp_path / name)
    with pytest.raises(OSError, match="not a regular file"):
        vrl.Model.load("/dev/null")


def test_learn_errors(tmp_path):
    with pytest.raises(ValueError, match="out: the run folder is required"):
        vrl.learn(env="sim")
    with pytest.raises(ValueError, match=r"max_trials must be in \[1, "):
        vrl.learn(env="sim", max_trials=0, out=tmp_path / "a")
    with pytest.raises(ValueError, match="seed must be a whole number"):
        vrl.learn(env="sim", seed="1", out=tmp_path / "a")
    with pytest.raises(ValueError, match="callback must be callable"):
        vrl.learn(env="sim", callback=3, out=tmp_path / "a")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError, match=r"output folder '.*file/sub': cannot create it"):
        vrl.learn(env="sim", max_trials=1, out=tmp_path / "file" / "sub")
    with pytest.raises(ValueError, match=r"model file '.*not_a_model.vrlm': not a vrl model file"):
        vrl.learn(env="sim", init=DATA / "not_a_model.vrlm", max_trials=1, out=tmp_path / "b")
    with pytest.raises(OSError, match=r"model file '/tmp': is a folder"):
        vrl.learn(env="sim", init="/tmp", max_trials=1, out=tmp_path / "c")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "mine.txt").write_text("x")
    with pytest.raises(OSError, match="holds files vrl does not write there"):
        vrl.learn(env="sim", max_trials=1, out=tmp_path / "full", force=True)
    assert (tmp_path / "full" / "mine.txt").exists()


def test_out_not_a_folder_and_force_with_init_inside(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError, match=r"output folder '.*file': not a folder"):
        vrl.learn(env="sim", max_trials=1, out=tmp_path / "file")
    vrl.learn(env="sim", max_trials=1, out=tmp_path / "r")
    with pytest.raises(ValueError, match=r"init '.*model.vrlm' is in out '.*r', which force would empty first"):
        vrl.learn(env="sim", max_trials=1, out=tmp_path / "r", init=tmp_path / "r" / "model.vrlm", force=True)


def test_full_disk_is_an_oserror(tmp_path):
    # a file size limit stands for a full disk, as in apps/cli/test/run_files.sh
    code = f"""
import resource, signal, vrl
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (8192, 8192))
try:
    vrl.learn(env="sim", max_trials=3000, out={str(tmp_path / 'r')!r})
except OSError as e:
    print(e)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"writing '{tmp_path / 'r'}/") and "failed: File too large" in r.stdout
    assert not (tmp_path / "r" / "summary.json").exists()


def test_interpreter_survives_every_bad_input(tmp_path):
    # the same bad inputs in a fresh interpreter, which must end normally after each
    code = f"""
import numpy as np, vrl
def expect(f):
    try:
        f()
    except (ValueError, OSError, RuntimeError) as e:
        return "OSError" if isinstance(e, OSError) else type(e).__name__
    raise SystemExit("no error")
e = vrl.make("virtual"); e.reset(seed=1)
print(expect(lambda: vrl.make("nope")), expect(lambda: e.step(np.array([np.nan]))),
      expect(lambda: e.step(np.ones(3))), expect(lambda: vrl.Model.load({str(tmp_path)!r})),
      expect(lambda: vrl.load_run({str(tmp_path / 'x')!r})), expect(lambda: e.step(1e308)))
e.close()
print(expect(lambda: e.step(0.0)))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["ValueError"] * 3 + ["OSError"] * 2 + ["ValueError", "RuntimeError"]
