#!/usr/bin/python3
"""Runs the calibration map of docs/results.md: `vrl study table1` on every cell of a map file,
then tabulates the five figures of each cell (simulation stage, virtual stage, real only,
simulation first, virtual first) and draws simulation first's saving against the world's lag.

  /usr/bin/python3 scripts/calibration_map.py docs/calibration/map.toml [--only NAME ...]
        [--seeds N] [--max-trials N] [--out runs/map] [--report docs/calibration]

Every cell is a study folder under --out, run with --resume: a stopped map continues from the
finished stages, and a cell grows by seeds. --report writes map.csv, map.json, map.md and
saving.{png,svg} from whatever cells have a table1.json, and says which cells are partial;
each cell names the vrl version it ran on. With --earlier DIR, a cell not yet run in --out is
taken from DIR (a map of an earlier build), marked with --earlier-label, and drawn as a series
of its own.

A cell (TOML, [[cell]]): name, group (one curve per group in the figure), config (a TOML file;
default configs/paper.toml), set (a list of "key=value", applied after the file's top-level
base_set unless the cell says base = false), seeds and max_trials (override the command line),
plot (false: in the tables but not drawn as a point of its group's curve).
Its x position in the figure, the world's lag, is measured from its runs (lag_ms below). A run that missed the stop rule counts at the cap and is marked.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tomllib

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def cell_sets(cell, base_set):
    return (base_set if cell.get("base", True) else []) + cell.get("set", [])


def run_cell(vrl, cell, out, seeds, max_trials, jobs):
    cmd = [vrl, "study", "table1", "--out", out, "--seeds", str(seeds), "--max-trials", str(max_trials),
           "--resume", "--quiet"]
    if jobs:
        cmd += ["--jobs", str(jobs)]
    cmd += ["--config", os.path.join(ROOT, cell.get("config", "configs/paper.toml"))]
    for kv in cell["sets"]:
        cmd += ["--set", kv]
    print("map:", cell["name"], " ".join(cmd[1:]), flush=True)
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL)
    if r.returncode != 0:
        print(f"map: cell {cell['name']} failed with exit code {r.returncode}", file=sys.stderr)
    return r.returncode


def setting(cell_sets, config, key, default):
    """The value a cell runs with: its last --set of key, else its config file's, else default."""
    for kv in reversed(cell_sets):
        k, v = kv.split("=", 1)
        if k == key:
            return float(v)
    sec, name = key.split(".")
    path = os.path.join(ROOT, config)
    t = tomllib.load(open(path, "rb")) if os.path.exists(path) else {}
    return float(t.get(sec, {}).get(name, default))


def hand_lag_ms(trace_csv):
    """How far (ms) the measured hand trails its plan in a trace.csv: the shift that best lays
    the measured hand over the plan, least squares over -20 to 80 ms in 0.5 ms steps. A row
    holds the hand measured at the end of its 20 ms period and the set point sent at its start,
    the plan one period earlier, so the plan at time t is the next row's command."""
    rows = [line.split(",") for line in open(trace_csv).read().split("\n")[1:] if line]
    t = [float(r[0]) for r in rows]
    xc = [float(r[1]) for r in rows]
    xm = [float(r[2]) for r in rows]
    if len(t) < 100:
        return None
    dt = t[1] - t[0]

    def cmd_at(tt):
        i = (tt - t[0]) / dt
        k = int(math.floor(i))
        if k < 0 or k + 1 >= len(t):
            return None
        f = i - k
        return xc[k] * (1 - f) + xc[k + 1] * f

    best = None
    for s10 in range(-40, 161):
        shift = s10 * 0.0005
        err, n = 0.0, 0
        for tt, m in zip(t, xm):
            c = cmd_at(tt + dt - shift)
            if c is not None:
                err += (m - c) ** 2
                n += 1
        if n and (best is None or err / n < best[1]):
            best = (shift, err / n)
    return 1000.0 * best[0]


def world_lag_ms(cell, out):
    """The lag of the real world as the learner meets it: the hand behind its plan (measured from
    the real-only stage's trace of the first seed), plus the tracker's latency, plus the line
    fit's lag for velocities (half its span)."""
    trace = os.path.join(out, "runs", "real_only", "seed1", "real", "trace.csv")
    if not os.path.exists(trace):
        return None
    hand = hand_lag_ms(trace)
    if hand is None:
        return None
    cfg = cell.get("config", "configs/paper.toml")
    rate = setting(cell["sets"], cfg, "tracker.rate_hz", 200.0)
    latency = setting(cell["sets"], cfg, "tracker.latency_s", 0.01)
    frames = setting(cell["sets"], cfg, "pendulum_estimator.window_frames", 8)
    return hand + 1000.0 * latency + 1000.0 * (frames - 1) / (2.0 * rate)


def stats(values, reached, cap):
    if not values:
        return None
    return {"per_seed": values, "reached": reached, "median": statistics.median(values),
            "min": min(values), "max": max(values), "all_reached": all(reached), "cap": cap}


def summarize(cell, out):
    path = os.path.join(out, "table1.json")
    if not os.path.exists(path):
        return None
    t = json.load(open(path))
    cap = t.get("trial_cap")
    rows = {c["name"]: c for c in t["conditions"]}
    fig = {"name": cell["name"], "group": cell.get("group", ""), "plot": cell.get("plot", True),
           "lag_ms": world_lag_ms(cell, out),
           "set": cell["sets"], "config": cell.get("config", "configs/paper.toml"),
           "seeds": t["seeds"], "cap": cap}
    # the first stages' own reached flags are not in table1.json: a stage at the cap is unreached
    sim = rows["sim_then_real"].get("first_stage_trials", [])
    vir = rows["virtual_then_real"].get("first_stage_trials", [])
    fig["sim_stage"] = stats(sim, [v < cap for v in sim], cap)
    fig["virtual_stage"] = stats(vir, [v < cap for v in vir], cap)
    for key, name in (("real_only", "real_only"), ("sim_first", "sim_then_real"),
                      ("virtual_first", "virtual_then_real")):
        r = rows[name]
        fig[key] = stats(r["trials"], r["reached"], cap)
    ro, sf = fig["real_only"], fig["sim_first"]
    if ro and sf:
        n = min(len(ro["per_seed"]), len(sf["per_seed"]))
        fig["sim_first_below_real_only"] = sum(sf["per_seed"][i] < ro["per_seed"][i] for i in range(n))
        fig["saving_pct"] = 100.0 * (1.0 - sf["median"] / ro["median"])
        # a saving computed from capped runs is only a bound
        fig["saving_is_bound"] = not (ro["all_reached"] and sf["all_reached"])
    return fig


def build_of(out):
    """The vrl version a cell's study ran on, from its table1.json's provenance."""
    t = json.load(open(os.path.join(out, "table1.json")))
    return t.get("provenance", {}).get("version", "unknown")


def cell_text(s):
    if s is None:
        return "—"
    capped = "" if s["all_reached"] else " (cap)"
    return f"{s['median']:g}{capped} ({s['min']:g}–{s['max']:g})"


def write_report(figs, report, map_file):
    os.makedirs(report, exist_ok=True)
    with open(os.path.join(report, "map.json"), "w") as f:
        json.dump({"map": os.path.relpath(map_file, ROOT), "cells": figs}, f, indent=1)
    cols = ["sim_stage", "virtual_stage", "real_only", "sim_first", "virtual_first"]
    with open(os.path.join(report, "map.csv"), "w") as f:
        f.write("name,group,lag_ms,seeds,cap," + ",".join(f"{c}_median,{c}_min,{c}_max,{c}_reached" for c in cols)
                + ",saving_pct,sim_first_below_real_only,build\n")
        for g in figs:
            row = [g["name"], g["group"], "" if g["lag_ms"] is None else f"{g['lag_ms']:g}", str(g["seeds"]), str(g["cap"])]
            for c in cols:
                s = g[c]
                row += ["", "", "", ""] if s is None else [f"{s['median']:g}", f"{s['min']:g}", f"{s['max']:g}",
                                                           f"{sum(s['reached'])}/{len(s['reached'])}"]
            row += [f"{g.get('saving_pct', float('nan')):.0f}", str(g.get("sim_first_below_real_only", "")),
                    g.get("build", "")]
            f.write(",".join(row) + "\n")
    lines = ["| cell | group | lag (ms) | seeds | sim stage | virtual stage | real only | sim first | virtual first | saving | sim < real | build |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for g in figs:
        saving = "—" if "saving_pct" not in g else f"{g['saving_pct']:.0f} %" + (" (bound)" if g["saving_is_bound"] else "")
        lag = "" if g["lag_ms"] is None else f"{g['lag_ms']:g}"
        lines.append(f"| {g['name']} | {g['group']} | {lag} | {g['seeds']} | " +
                     " | ".join(cell_text(g[c]) for c in cols) +
                     f" | {saving} | {g.get('sim_first_below_real_only', '—')}/{g['seeds']} | {g.get('build', '')} |")
    with open(os.path.join(report, "map.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    draw(figs, report)


def draw(figs, report):
    groups = {}
    for g in figs:
        # both runs at the cap: the saving is unknown, not zero
        both_capped = g.get("real_only") and not g["real_only"]["all_reached"] and \
            g.get("sim_first") and not g["sim_first"]["all_reached"]
        if g.get("lag_ms") is not None and "saving_pct" in g and g["group"] and g.get("plot", True) and not both_capped:
            groups.setdefault(g["group"], []).append(g)
    if not groups:
        return
    data = os.path.join(report, "saving.dat")
    with open(data, "w") as f:
        for name, cells in groups.items():
            f.write(f'"{name}"\n')
            for g in sorted(cells, key=lambda c: c["lag_ms"]):
                f.write(f"{g['lag_ms']:g} {g['saving_pct']:.2f}\n")
            f.write("\n\n")
    plots = ", ".join(f"'{data}' index {i} with linespoints lw 2 pt 7 title columnheader(1)"
                      for i in range(len(groups)))
    for term, ext in (("pngcairo size 900,560 font 'sans,11'", "png"), ("svg size 900,560", "svg")):
        script = "\n".join([
            f"set terminal {term}", f"set output '{os.path.join(report, 'saving.' + ext)}'", "set termoption noenhanced",
            "set title 'Simulation first: real trials saved against real only (median over seeds)'",
            "set xlabel 'lag of the real world: hand behind its plan + tracker latency + estimator lag (ms)'",
            "set ylabel 'saving (%)'", "set yrange [-20:105]", "set grid", "set key bottom left",
            "set arrow from graph 0, first 61 to graph 1, first 61 nohead dt 2 lc rgb 'gray40'",
            "set label 'paper: 61 %' at graph 0.85, first 65 tc rgb 'gray40'",
            f"plot {plots}"])
        r = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True)
        if r.returncode != 0:
            raise SystemExit(f"map: gnuplot failed on saving.{ext}: {r.stderr.strip()}")
    os.remove(data)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map", help="map file (TOML, [[cell]] tables)")
    ap.add_argument("--only", nargs="*", default=[], help="run only these cells (by name)")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--max-trials", type=int, default=4000)
    ap.add_argument("--jobs", type=int, default=0)
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "map"))
    ap.add_argument("--report", default="", help="folder for map.{csv,json,md} and saving.{png,svg}")
    ap.add_argument("--no-run", action="store_true", help="only tabulate what is there")
    ap.add_argument("--vrl", default=os.path.join(ROOT, "build", "bin", "vrl"))
    ap.add_argument("--earlier", default="", metavar="DIR",
                    help="with --report: a cell not in --out is taken from this map folder of an earlier build, "
                         "marked so in the tables and drawn as a series of its own")
    ap.add_argument("--earlier-label", default="earlier build", help="how the tables name --earlier's build")
    a = ap.parse_args()
    spec = tomllib.load(open(a.map, "rb"))
    cells = spec["cell"]
    for c in cells:
        c["sets"] = cell_sets(c, spec.get("base_set", []))
    names = [c["name"] for c in cells]
    for n in a.only:
        if n not in names:
            raise SystemExit(f"map: no cell named '{n}' in {a.map}")
    failed = 0
    if not a.no_run:
        for c in cells:
            if a.only and c["name"] not in a.only:
                continue
            failed += run_cell(a.vrl, c, os.path.join(a.out, c["name"]), c.get("seeds", a.seeds),
                               c.get("max_trials", a.max_trials), a.jobs) != 0
    figs = []
    for c in cells:
        f = summarize(c, os.path.join(a.out, c["name"]))
        if f is not None:
            f["build"] = build_of(os.path.join(a.out, c["name"]))
        elif a.earlier:
            f = summarize(c, os.path.join(a.earlier, c["name"]))
            if f is not None:
                f["build"] = a.earlier_label
                # drawn apart from this build's points, as a series of its own
                if f["group"]:
                    f["group"] = f"{f['group']} ({a.earlier_label})"
        if f is not None:
            figs.append(f)
    if a.report:
        write_report(figs, a.report, a.map)
    for g in figs:
        print(f"{g['name']:28s} seeds {g['seeds']}: sim {cell_text(g['sim_stage'])}; virtual {cell_text(g['virtual_stage'])}; "
              f"real {cell_text(g['real_only'])}; sim first {cell_text(g['sim_first'])}; virtual first {cell_text(g['virtual_first'])}")
    missing = [c["name"] for c in cells if c["name"] not in {g["name"] for g in figs}]
    if missing:
        print("map: not run yet (partial map):", ", ".join(missing))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
