"""Run and study folders as pandas DataFrames (Debian's python3-pandas)."""

import errno
import json
import os
import tomllib
from dataclasses import dataclass, field

import pandas as pd

# trials.csv's `success` is 0/1 and `end` one of these; kept as the file says
_TRIAL_COLUMNS = ["trial", "steps", "hold_s", "units_critic", "units_actor", "success", "end"]


@dataclass
class Run:
    """A run folder of `vrl learn` (or of a study's stage)."""

    path: str
    trials: pd.DataFrame     # trials.csv: one row per trial
    trace: pd.DataFrame      # trace.csv: the first trace_seconds of the last trial
    summary: dict            # summary.json ({} if the run did not finish)
    config: dict = field(repr=False, default_factory=dict)  # config.toml, every setting


@dataclass
class Study:
    """A folder of `vrl study table1`."""

    path: str
    table: pd.DataFrame   # table1.json: one row per condition and seed
    trials: pd.DataFrame  # every stage's trials.csv, with condition, seed and stage columns
    summary: dict = field(repr=False, default_factory=dict)  # table1.json as written


def _need(path, what):
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, f"{what} '{path}' does not exist", path)


def _read_csv(path, what):
    _need(path, what)
    try:
        return pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ValueError(f"{what} '{path}': not a vrl CSV file ({e})") from None


def _read_json(path, what):
    _need(path, what)
    with open(path, encoding="utf-8") as f:
        try:
            return json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{what} '{path}': malformed JSON ({e})") from None


def load_run(dir):
    """trials.csv and trace.csv of a run folder as DataFrames, with its summary and config."""
    dir = os.fspath(dir)
    _need(dir, "run folder")
    if not os.path.isdir(dir):
        raise NotADirectoryError(errno.ENOTDIR, f"run folder '{dir}' is not a folder", dir)
    trials = _read_csv(os.path.join(dir, "trials.csv"), "trials file")
    missing = [c for c in _TRIAL_COLUMNS if c not in trials.columns]
    if missing:
        raise ValueError(f"trials file '{os.path.join(dir, 'trials.csv')}' lacks the columns {missing}")
    trace_path = os.path.join(dir, "trace.csv")
    trace = _read_csv(trace_path, "trace file") if os.path.exists(trace_path) else pd.DataFrame(
        columns=["t_s", "x_command_m", "x_measured_m", "theta_deg"])
    # an unfinished run has no summary yet; its trials.csv holds the complete rows so far
    summary_path = os.path.join(dir, "summary.json")
    summary = _read_json(summary_path, "summary") if os.path.exists(summary_path) else {}
    config = {}
    config_path = os.path.join(dir, "config.toml")
    if os.path.exists(config_path):
        with open(config_path, "rb") as f:
            try:
                config = tomllib.load(f)
            except tomllib.TOMLDecodeError as e:
                raise ValueError(f"config '{config_path}': malformed TOML ({e})") from None
    return Run(dir, trials, trace, summary, config)


def load_study(dir):
    """table1.json of a study folder as a DataFrame, and every stage's trials."""
    dir = os.fspath(dir)
    _need(dir, "study folder")
    table = _read_json(os.path.join(dir, "table1.json"), "study table")
    try:
        conditions = table["conditions"]
        stages = table["time"]["stages"]
    except (KeyError, TypeError):
        raise ValueError(f"study table '{os.path.join(dir, 'table1.json')}' lacks 'conditions' or "
                         "'time.stages'") from None
    # the per-seed lists are in seed order, as the real stages of time.stages are
    rows = []
    for cond in conditions:
        seeds = sorted(s["seed"] for s in stages if s["condition"] == cond["name"] and s["stage"] == "real")
        first = cond.get("first_stage_trials", [None] * len(seeds))
        for i, seed in enumerate(seeds):
            rows.append({"condition": cond["name"], "seed": seed, "trials": cond["trials"][i],
                         "reached": cond["reached"][i], "first_stage_trials": first[i],
                         "paper": cond["paper"], "stages": "+".join(cond["stages"])})
    frame = pd.DataFrame(rows, columns=["condition", "seed", "trials", "reached", "first_stage_trials",
                                        "paper", "stages"])
    parts = []
    for s in stages:
        run_dir = os.path.join(dir, "runs", s["condition"], f"seed{s['seed']}", s["stage"])
        t = _read_csv(os.path.join(run_dir, "trials.csv"), "trials file")
        t.insert(0, "stage", s["stage"])
        t.insert(0, "seed", s["seed"])
        t.insert(0, "condition", s["condition"])
        parts.append(t)
    trials = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(
        columns=["condition", "seed", "stage"] + _TRIAL_COLUMNS)
    return Study(dir, frame, trials, table)
