#!/usr/bin/python3
"""Learning curves over seeds: the median hold time against trial, with the range over seeds as a
band, one curve per sweep or study folder. A run that has ended (met the stop rule) keeps its
last trial's hold time from then on, so every seed counts at every trial.

  /usr/bin/python3 scripts/learning_curves.py OUT.png LABEL=RUNS_DIR [LABEL=RUNS_DIR ...]

RUNS_DIR is a folder whose */trials.csv files (searched recursively) are the seeds, e.g. a
`vrl sweep` cell: runs/sweep/runs/base. OUT.png is written, and OUT.svg beside it.
"""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def holds(path):
    with open(path, newline="") as f:
        return [float(r["hold_s"]) for r in csv.DictReader(f)]


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    out = sys.argv[1]
    fig, ax = plt.subplots(figsize=(9, 5.2))
    for arg in sys.argv[2:]:
        label, _, folder = arg.partition("=")
        runs = [holds(p) for p in sorted(glob.glob(os.path.join(folder, "**", "trials.csv"), recursive=True))]
        if not runs:
            raise SystemExit(f"learning_curves: no trials.csv under {folder}")
        n = max(len(r) for r in runs)
        med, lo, hi = [], [], []
        for k in range(n):
            v = sorted(r[k] if k < len(r) else r[-1] for r in runs)
            m = len(v)
            med.append(v[m // 2] if m % 2 else 0.5 * (v[m // 2 - 1] + v[m // 2]))
            lo.append(v[0])
            hi.append(v[-1])
        x = range(1, n + 1)
        line, = ax.plot(x, med, lw=1.6, label=f"{label}: median of {len(runs)} seeds")
        ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.18, lw=0)
    ax.set_xscale("log")
    # a hold is a few seconds until the policy works, then the full 600 s: a log scale shows both
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("hold time [s] (600 s = a success)")
    ax.set_title("Learning in sim: median hold time and range over seeds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    fig.savefig(os.path.splitext(out)[0] + ".svg")


if __name__ == "__main__":
    main()
