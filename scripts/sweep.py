#!/usr/bin/env python3
"""Runs `vrl learn` over several seeds for one or more settings and prints trials statistics.

  scripts/sweep.py --seeds 10 --label gamma0.9 --set learner.gamma=0.9 [--set ...] [--config F]

Each setting is a group of --set flags after a --label. Results: reached/seeds, median and range
of trials to the stop rule (runs that did not reach it count at the cap). Output folders are
kept under --out for inspection.
"""
import argparse, concurrent.futures as cf, json, os, statistics, subprocess, sys

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--vrl", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin", "vrl"))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--max-trials", type=int, default=8000)
    ap.add_argument("--out", default="/tmp/vrl-sweep")
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--env", default="sim")
    ap.add_argument("--init", default="", help="model to continue from (use {seed} for per-seed)")
    a, rest = ap.parse_known_args()
    # groups: --label NAME [--config F] [--set k=v]...
    groups, cur = [], None
    it = iter(rest)
    for tok in it:
        if tok == "--label":
            cur = {"label": next(it), "sets": [], "config": ""}
            groups.append(cur)
        elif tok == "--set":
            cur["sets"].append(next(it))
        elif tok == "--config":
            cur["config"] = next(it)
    if not groups:
        groups = [{"label": "default", "sets": [], "config": ""}]
    jobs = []
    for g in groups:
        for s in range(a.first_seed, a.first_seed + a.seeds):
            out = os.path.join(a.out, g["label"], f"seed{s}")
            cmd = [a.vrl, "learn", "--env", a.env, "--seed", str(s), "--out", out,
                   "--max-trials", str(a.max_trials), "--quiet",
                   "--force"]  # a sweep's folders are its own: a new sweep replaces the last
            if g["config"]: cmd += ["--config", g["config"]]
            if a.init: cmd += ["--init", a.init.format(seed=s)]
            for kv in g["sets"]: cmd += ["--set", kv]
            jobs.append((g["label"], s, out, cmd))
    def run(job):
        label, s, out, cmd = job
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        return label, s, json.load(open(os.path.join(out, "summary.json")))
    res = {}
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for label, s, d in ex.map(run, jobs):
            res.setdefault(label, []).append((s, d))
    for g in groups:
        rows = sorted(res[g["label"]], key=lambda r: r[0])
        trials = [d["trials"] for _, d in rows]
        reached = sum(d["reached"] for _, d in rows)
        units = [d["units_critic"] for _, d in rows]
        print(f"{g['label']:<28} reached {reached}/{len(rows)}  median {statistics.median(trials):7.1f}"
              f"  range {min(trials)}-{max(trials)}  units median {statistics.median(units):.0f}"
              f"  per-seed {trials}")
        sys.stdout.flush()

if __name__ == "__main__":
    main()
