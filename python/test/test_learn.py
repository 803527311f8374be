"""vrl.learn: the run of `vrl learn`, the same files byte for byte, and its per-trial callback."""

import json
import subprocess
import sys

import pytest

import vrl
from conftest import SOURCE, run_cli

RUN_FILES = ["config.toml", "trials.csv", "model.vrlm", "trace.csv"]


def assert_same_run(a, b):
    for f in RUN_FILES:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    # summary.json too, but for the one field that is not reproducible
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa.pop("wall_s") >= 0 and sb.pop("wall_s") >= 0
    # and for where it ran: the same build and machine, but its own call and time
    pa, pb = sa.pop("provenance"), sb.pop("provenance")
    assert pa["command_line"].startswith("python: vrl.learn(") and pb["command_line"].startswith("/")
    for p in (pa, pb):
        del p["command_line"], p["utc_date"]
    assert pa == pb
    assert sa == sb


def test_sim_same_files_as_the_cli(tmp_path, vrl_bin):
    py, cli = tmp_path / "py", tmp_path / "cli"
    summary = vrl.learn(env="sim", seed=3, max_trials=30, out=py)
    run_cli(vrl_bin, "learn", "--env", "sim", "--seed", 3, "--max-trials", 30, "--out", cli, "--quiet")
    assert_same_run(py, cli)
    assert summary == json.loads((py / "summary.json").read_text())
    assert summary["trials"] == 30 and summary["env"] == "sim" and summary["seed"] == 3


def test_config_set_and_init_same_as_the_cli(tmp_path, vrl_bin):
    # a config file, --set overridden by --seed, then a transfer to virtual with --init
    fast = SOURCE / "configs" / "fast.toml"
    py, cli = tmp_path / "py", tmp_path / "cli"
    vrl.learn(config=fast, set=["learner.gamma=0.97", "run.seed=9"], seed=4, max_trials=15, out=py / "s")
    run_cli(vrl_bin, "learn", "--config", fast, "--set", "learner.gamma=0.97", "--set", "run.seed=9",
            "--seed", 4, "--max-trials", 15, "--out", cli / "s", "--quiet")
    assert_same_run(py / "s", cli / "s")
    with pytest.warns(UserWarning, match="never met the stop rule"):
        vrl.learn(env="virtual", init=py / "s" / "model.vrlm", seed=4, max_trials=3, out=py / "v")
    run_cli(vrl_bin, "learn", "--env", "virtual", "--init", py / "s" / "model.vrlm", "--seed", 4,
            "--max-trials", 3, "--out", cli / "v", "--quiet")
    # the same but for the recorded initial model's path, which names each run's own
    for f in ["trials.csv", "trace.csv", "config.toml"]:
        assert (py / "v" / f).read_bytes() == (cli / "v" / f).read_bytes(), f
    sa, sb = (json.loads((d / "v" / "summary.json").read_text()) for d in (py, cli))
    assert sa["init_model"]["units"] == sb["init_model"]["units"] > 0
    assert {k: v for k, v in sa.items() if k not in ("wall_s", "init_model", "provenance")} == \
           {k: v for k, v in sb.items() if k not in ("wall_s", "init_model", "provenance")}


def test_init_from_the_same_model_same_files(tmp_path, vrl_bin, sim_run):
    # both read one initial model, so every file matches, the recorded path too
    model = sim_run[0] / "model.vrlm"
    with pytest.warns(UserWarning, match="never met the stop rule"):
        vrl.learn(env="real", init=model, seed=1, max_trials=3, out=tmp_path / "py")
    run_cli(vrl_bin, "learn", "--env", "real", "--init", model, "--seed", 1, "--max-trials", 3,
            "--out", tmp_path / "cli", "--quiet")
    assert_same_run(tmp_path / "py", tmp_path / "cli")


def test_callback_gets_every_trials_row(tmp_path):
    rows = []
    vrl.learn(env="sim", seed=5, max_trials=12, out=tmp_path / "r", callback=rows.append)
    run = vrl.load_run(tmp_path / "r")
    assert [r["trial"] for r in rows] == list(range(1, 13))
    # the rows of trials.csv as pandas reads them, value for value and type for type
    file_rows = run.trials.to_dict("records")
    assert rows == file_rows
    assert [type(r["success"]) for r in rows] == [int] * 12


def test_callback_error_ends_the_run_with_files_complete(tmp_path):
    class Stop(Exception):
        pass

    def callback(row):
        if row["trial"] == 4:
            raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        vrl.learn(env="sim", seed=5, max_trials=50, out=tmp_path / "r", callback=callback)
    run = vrl.load_run(tmp_path / "r")
    assert len(run.trials) == 4 and run.summary["trials"] == 4 and run.summary["interrupted"] is True
    assert vrl.Model.load(tmp_path / "r" / "model.vrlm").units == run.trials["units_critic"].iloc[-1]


def test_out_is_one_run_per_folder(tmp_path):
    vrl.learn(env="sim", seed=1, max_trials=2, out=tmp_path / "r")
    with pytest.raises(OSError, match="already holds files"):
        vrl.learn(env="sim", seed=1, max_trials=2, out=tmp_path / "r")
    assert vrl.learn(env="sim", seed=2, max_trials=3, out=tmp_path / "r", force=True)["trials"] == 3


def test_ctrl_c_ends_the_run_after_the_trial(tmp_path):
    # in a child: a thread sends SIGINT once trial 1 is in, at whatever point the run is then
    # (in a trial, with the GIL released, or between trials); the run ends with every file whole
    code = f"""
import os, signal, threading, vrl
first = threading.Event()
threading.Thread(target=lambda: (first.wait(), os.kill(os.getpid(), signal.SIGINT)), daemon=True).start()
try:
    vrl.learn(env="virtual", seed=1, out={str(tmp_path / 'r')!r}, callback=lambda row: first.set())
except KeyboardInterrupt:
    print("interrupted")
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout == "interrupted\n", r.stderr
    run = vrl.load_run(tmp_path / "r")
    assert run.summary["interrupted"] is True and not run.summary["reached"]
    assert 1 <= len(run.trials) == run.summary["trials"] < 30000
    assert vrl.Model.load(tmp_path / "r" / "model.vrlm").header["provenance"]["trials"] == len(run.trials)
