#!/usr/bin/python3
"""vrl from Python, as in a notebook: learn in the computer simulation, transfer the model to
virtual space, and plot both learning curves (hold time per trial, the paper's Fig. 6) in a PNG.

    bash scripts/build.sh
    PYTHONPATH=build/python /usr/bin/python3 examples/notebook.py --out runs/nb
    PYTHONPATH=build/python /usr/bin/python3 examples/notebook.py --out runs/nb --max-trials 50 --force

Needs the vrl module (built into build/python by scripts/build.sh) and Debian's
python3-matplotlib and python3-pandas (or examples/requirements.txt with another Python 3.11).
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")  # a file, no display
import matplotlib.pyplot as plt  # noqa: E402

import vrl  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description="learn in sim, transfer to virtual, plot both curves")
    ap.add_argument("--out", required=True, help="folder for the two runs and learning.png")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-trials", type=int, default=None, help="trial cap of each stage")
    ap.add_argument("--force", action="store_true", help="replace the runs in --out")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    sim_dir, virtual_dir = os.path.join(args.out, "sim"), os.path.join(args.out, "virtual")

    # a live line per 100 trials, from the per-trial callback
    def progress(stage):
        def show(row):
            if row["trial"] % 100 == 0:
                print(f"  {stage} trial {row['trial']}: held {row['hold_s']:.1f} s, {row['units_critic']} units")
        return show

    sim = vrl.learn(env="sim", seed=args.seed, max_trials=args.max_trials, out=sim_dir, force=args.force,
                    callback=progress("sim"))
    print(f"sim: {sim['trials']} trials, stop rule {'met' if sim['reached'] else 'not met'}")
    virtual = vrl.learn(env="virtual", seed=args.seed, max_trials=args.max_trials, force=args.force,
                        init=os.path.join(sim_dir, "model.vrlm"), out=virtual_dir, callback=progress("virtual"))
    print(f"virtual after sim: {virtual['trials']} trials, stop rule {'met' if virtual['reached'] else 'not met'}")

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, run_dir in [("simulation", sim_dir), ("virtual space, from the simulation's model", virtual_dir)]:
        trials = vrl.load_run(run_dir).trials
        ax.plot(trials["trial"], trials["hold_s"], drawstyle="steps-mid", label=name)
    ax.set_xlabel("trial")
    ax.set_ylabel("hold time (s)")
    ax.set_title(f"vrl, seed {args.seed}: learning in simulation, then in virtual space")
    ax.legend()
    fig.tight_layout()
    png = os.path.join(args.out, "learning.png")
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
