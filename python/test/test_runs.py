"""vrl.load_run and vrl.load_study: run and study folders as DataFrames."""

import json

import pandas as pd
import pytest

import vrl
from conftest import run_cli


def test_load_run(sim_run):
    out, summary = sim_run
    run = vrl.load_run(out)
    assert list(run.trials.columns) == ["trial", "steps", "hold_s", "units_critic", "units_actor", "success", "end"]
    assert list(run.trace.columns) == ["t_s", "x_command_m", "x_measured_m", "theta_deg"]
    assert len(run.trials) == summary["trials"] == 40
    assert run.trials["trial"].tolist() == list(range(1, 41))
    assert set(run.trials["end"]) <= {"success", "failure", "fault"}
    assert run.trials["steps"].sum() == summary["steps"]
    # the trace is the last trial's first minute, one row per control period
    assert len(run.trace) == min(run.trials["steps"].iloc[-1], 3000)
    assert run.summary == summary
    assert run.config["run"]["seed"] == 2 and run.config["learner"]["gamma"] == 0.98
    assert pd.api.types.is_float_dtype(run.trace["theta_deg"])


def test_load_study(tmp_path, vrl_bin):
    out = tmp_path / "study"
    run_cli(vrl_bin, "study", "table1", "--seeds", 2, "--max-trials", 2, "--out", out, "--quiet")
    study = vrl.load_study(out)
    table = json.loads((out / "table1.json").read_text())
    assert list(study.table.columns) == ["condition", "seed", "trials", "reached", "first_stage_trials",
                                         "paper", "stages"]
    assert study.table[["condition", "seed"]].values.tolist() == [
        [c, s] for c in ["real_only", "sim_then_real", "virtual_then_real"] for s in (1, 2)]
    assert study.table["trials"].tolist() == [t for c in table["conditions"] for t in c["trials"]]
    assert study.table["paper"].tolist() == [1021.0] * 2 + [401.0] * 2 + [11.0] * 2
    assert study.table["first_stage_trials"].isna().tolist() == [True] * 2 + [False] * 4
    assert study.table["stages"].tolist() == ["real"] * 2 + ["sim+real"] * 2 + ["virtual+real"] * 2
    # 2 seeds, 5 stages, 2 trials each
    assert len(study.trials) == 20
    assert list(study.trials.columns[:4]) == ["condition", "seed", "stage", "trial"]
    one = study.trials.query("condition == 'sim_then_real' and seed == 2 and stage == 'sim'")
    direct = vrl.load_run(out / "runs" / "sim_then_real" / "seed2" / "sim").trials
    assert one.drop(columns=["condition", "seed", "stage"]).reset_index(drop=True).equals(direct)
    assert study.summary == table


def test_missing_folders_and_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="run folder '.*nope' does not exist"):
        vrl.load_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="trials file '.*trials.csv' does not exist"):
        vrl.load_run(tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match="study table '.*table1.json' does not exist"):
        vrl.load_study(tmp_path / "empty")
    (tmp_path / "empty" / "table1.json").write_text("{")
    with pytest.raises(ValueError, match="malformed JSON"):
        vrl.load_study(tmp_path / "empty")
    (tmp_path / "f").write_text("")
    with pytest.raises(NotADirectoryError):
        vrl.load_run(tmp_path / "f")
