#!/usr/bin/python3
"""Speed of the Python binding (issue 14, item 4): a benchmark, not a test.

1. A Python loop of step() on vrl.make("sim"), against the same loop over eq. (1) and the
   min-jerk planner written here in pure Python (the same arithmetic as src/vrl/tasks and
   src/vrl/robot), both returning Gymnasium's 5-tuple with a NumPy observation.
2. vrl.learn against `vrl learn` for the same run (wall time, process start included for the CLI).
3. Two threads stepping two environments against one (step() releases the GIL).

    PYTHONPATH=build/python /usr/bin/python3 bench/python_step.py [--steps N] [--trials N]
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np

import vrl

ROOT = pathlib.Path(__file__).resolve().parents[1]


class PurePythonSim:
    """The sim environment of src/vrl/envs/sim_env.cpp with the default config, in Python."""

    alpha1, dt, g, length = 0.01, 0.02, 9.81, 0.9  # eq. (1), the paper's values
    move_s, steps_per_decision = 0.1, 5
    x_max, theta_max = 0.15, math.radians(12.0)

    def reset(self, theta0):
        self.theta, self.theta_dot = theta0, 0.0
        self.c = [0.0] * 6  # the move's quintic coefficients
        self.xf = 0.0
        self.t = 0.0  # time in the move
        self.steps = 0
        return np.array([self.theta, 0.0, 0.0, 0.0]), {}

    def at(self, t):
        c = self.c
        if t <= 0.0:
            return c[0], c[1], 2.0 * c[2]
        if t >= self.move_s:
            return self.xf, 0.0, 0.0
        x = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))
        v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])))
        a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]))
        return x, v, a

    def step(self, u):
        x0, v0, a0 = self.at(self.t)
        T = self.move_s
        T2 = T * T
        T3 = T2 * T
        T4 = T3 * T
        T5 = T4 * T
        d = (x0 + u) - x0
        self.c = [x0, v0, 0.5 * a0, (20.0 * d - 12.0 * v0 * T - 3.0 * a0 * T2) / (2.0 * T3),
                  (-30.0 * d + 16.0 * v0 * T + 3.0 * a0 * T2) / (2.0 * T4),
                  (12.0 * d - 6.0 * v0 * T - a0 * T2) / (2.0 * T5)]
        self.xf, self.t = x0 + u, 0.0
        terminated = False
        n = 0
        for _ in range(self.steps_per_decision):
            t0, t1 = self.t, self.t + self.dt
            xddot = (self.at(t1)[1] - self.at(t0)[1]) / (t1 - t0)  # the period's mean acceleration
            # eq. (1), semi-implicit Euler
            self.theta_dot = (1.0 - self.alpha1) * self.theta_dot + self.g * self.dt / self.length * (
                math.sin(self.theta) + xddot * math.cos(self.theta) / self.g)
            self.theta += self.dt * self.theta_dot
            self.t = t1
            n += 1
            x = self.at(t1)[0]
            if not (abs(x) <= self.x_max and abs(self.theta) <= self.theta_max):
                terminated = True
                break
        self.steps += n
        x, v, _ = self.at(self.t)
        truncated = not terminated and self.steps >= 30000
        info = {"x_command_m": x, "x_measured_m": x, "t_s": self.steps * self.dt, "control_steps": n}
        return np.array([self.theta, self.theta_dot, x, v]), -1.0 if terminated else 0.0, terminated, truncated, info


def policy(obs):
    # a hand-tuned linear balancer that holds the pole for minutes, so resets are rare
    return 0.02 * math.tanh(-50.0 * obs[0] - 5.0 * obs[1] + 5.0 * obs[2] + 5.0 * obs[3])


def loop(env, n, reset, wrap):
    obs, _ = reset()
    t0 = time.perf_counter()
    for _ in range(n):
        obs, _, terminated, truncated, _ = env.step(wrap(policy(obs)))
        if terminated or truncated:
            obs, _ = reset()
    return (time.perf_counter() - t0) / n


def threads(name, n, k):
    """Decisions per second of k threads, each stepping its own environment n times."""
    import threading
    envs = [vrl.make(name) for _ in range(k)]
    for i, e in enumerate(envs):
        e.reset(seed=i + 1)
    start = threading.Barrier(k + 1)

    def run(e):
        start.wait()
        obs, _ = e.reset(seed=1)
        for _ in range(n):
            obs, _, terminated, truncated, _ = e.step(float(policy(obs)))
            if terminated or truncated:
                obs, _ = e.reset()

    ts = [threading.Thread(target=run, args=(e,)) for e in envs]
    for t in ts:
        t.start()
    start.wait()
    t0 = time.perf_counter()
    for t in ts:
        t.join()
    return k * n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200000)
    ap.add_argument("--trials", type=int, default=None, help="sim run's trial cap (default: the stop rule)")
    ap.add_argument("--virtual-trials", type=int, default=40)
    ap.add_argument("--vrl", default=str(ROOT / "build" / "bin" / "vrl"))
    ap.add_argument("--threads-only", action="store_true", help="only the two-thread figure")
    args = ap.parse_args()

    # step() runs without the GIL: two threads on two real-task environments, against one
    n = max(args.steps // 100, 200)
    one, two = threads("real", n, 1), threads("real", n, 2)
    print(f"real environment, decisions per second: one thread {one:.0f}, two threads on two "
          f"environments {two:.0f} together ({two / one:.2f}x)")
    if args.threads_only:
        return

    # the pure-Python eq. (1) is the binding's: one trial side by side
    env, py = vrl.make("sim"), PurePythonSim()
    obs, _ = env.reset(seed=1)
    pobs, _ = py.reset(obs[0])
    worst = 0.0
    for _ in range(50):
        a = policy(obs)
        obs, *_ = env.step([a])
        pobs, *_ = py.step(a)
        worst = max(worst, float(np.max(np.abs(obs - pobs))))
    print(f"pure-Python eq. (1) against the binding over 50 decisions: largest difference {worst:.3g}")

    seed = iter(range(10**9))
    t_float = loop(env, args.steps, lambda: env.reset(seed=next(seed)), float)
    t_array = loop(env, args.steps, lambda: env.reset(seed=next(seed)), lambda u: np.array([u]))
    rng = np.random.default_rng(1)
    t_py = loop(py, args.steps, lambda: py.reset(math.radians(1.0) * rng.normal()), float)
    print(f"step, per decision (5 control steps): pure Python {t_py * 1e6:.2f} us; binding "
          f"{t_float * 1e6:.2f} us with a float action ({t_py / t_float:.1f}x faster), "
          f"{t_array * 1e6:.2f} us with a (1,) array ({t_py / t_array:.1f}x faster)")

    # the same runs both ways, alternating, 3 times: the sim run to its stop rule, a capped
    # virtual run; summary.json's wall_s is the run itself, the process's wall time adds the
    # CLI's start (and for vrl.learn, nothing: the module is loaded)
    for env_name, cap in [("sim", args.trials), ("virtual", args.virtual_trials)]:
        runs = {"vrl.learn": [], "vrl learn": []}
        with tempfile.TemporaryDirectory() as tmp:
            for i in range(3):
                cap_args = [] if cap is None else ["--max-trials", str(cap)]
                out = os.path.join(tmp, f"py{i}")
                t0 = time.perf_counter()
                s = vrl.learn(env=env_name, seed=1, max_trials=cap, out=out)
                runs["vrl.learn"].append((time.perf_counter() - t0, s["wall_s"]))
                out = os.path.join(tmp, f"cli{i}")
                t0 = time.perf_counter()
                subprocess.run([args.vrl, "learn", "--env", env_name, "--seed", "1", *cap_args, "--quiet",
                                "--out", out], check=True, stdout=subprocess.DEVNULL)
                wall = time.perf_counter() - t0
                with open(os.path.join(out, "summary.json")) as f:
                    runs["vrl learn"].append((wall, json.load(f)["wall_s"]))
        med = {k: (statistics.median(w for w, _ in v), statistics.median(r for _, r in v)) for k, v in runs.items()}
        (pw, pr), (cw, cr) = med["vrl.learn"], med["vrl learn"]
        print(f"learn, {env_name}, seed 1, {s['trials']} trials, {s['steps']} control steps (median of 3): "
              f"vrl.learn {pw:.3f} s (run {pr:.3f} s), vrl learn {cw:.3f} s (run {cr:.3f} s): "
              f"ratio {pw / cw:.2f} wall, {pr / cr:.2f} run")

if __name__ == "__main__":
    main()
