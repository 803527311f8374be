#!/usr/bin/env bash
# Prints issue 26's three speed figures against their goals, each measured in one run:
#   the arm control period over bare mj_step of the same model    (vrl_arm_bench BM_ArmOverMjStep)
#   vrl's sim learner over a plain one, whole-loop steps per second (vrl_bench BM_LearnerLoop)
#   the main job's wall time (with --main-job: `vrl study table1`, about 10 minutes)
# Usage: scripts/bench-goals.sh [--main-job] [BUILD_DIR]
# The machine is shared and noisy: compare ratios, and repeat before believing a small change.
set -euo pipefail
cd "$(dirname "$0")/.."
main_job=0
if [ "${1:-}" = --main-job ]; then main_job=1; shift; fi
build=${1:-build}
py=/usr/bin/python3
for b in vrl vrl_bench vrl_arm_bench; do
  [ -x "$build/bin/$b" ] || { echo "bench-goals: $build/bin/$b is missing (build with VRL_BUILD_BENCH=ON)" >&2; exit 2; }
done
work=$(mktemp -d "${TMPDIR:-/tmp}/vrl-bench-goals.XXXXXX")
trap 'rm -rf "$work"' EXIT

"$build/bin/vrl_arm_bench" --benchmark_filter='BM_ArmOverMjStep' --benchmark_format=json >"$work/arm.json"
# three rounds of both learners, alternating, so that load falls on both alike
"$build/bin/vrl_bench" --benchmark_filter='BM_LearnerLoop' --benchmark_repetitions=3 \
  --benchmark_format=json >"$work/learner.json"

"$py" - "$work/arm.json" "$work/learner.json" <<'EOF'
import json, statistics, sys
arm = json.load(open(sys.argv[1]))["benchmarks"]
lrn = json.load(open(sys.argv[2]))["benchmarks"]
def verdict(ok): return "met" if ok else "NOT met"
for b in arm:
    r = b["ratio"]
    print(f"{b['name']:<32} vrl {b['arm_us']:7.1f} us, mj_step {b['mj_step_us']:7.1f} us a period: "
          f"ratio {r:.2f} (goal <= 1.3: {verdict(r <= 1.3)})")
runs = {}
for b in lrn:
    if b.get("run_type") == "aggregate": continue
    kind = "vrl" if "VrlLearner" in b["name"] else "plain"
    runs.setdefault(kind, []).append(b["steps_per_s"])
v, p = statistics.median(runs["vrl"]), statistics.median(runs["plain"])
ratios = [a / b for a, b in zip(runs["vrl"], runs["plain"])]
print(f"{'BM_LearnerLoop (sim, paper config)':<32} vrl {v/1e6:.2f} M, plain {p/1e6:.2f} M steps/s (medians of "
      f"{len(ratios)}): ratio {v/p:.2f}, per round {', '.join(f'{r:.2f}' for r in ratios)} "
      f"(goal >= 3: {verdict(v / p >= 3)})")
EOF

if [ $main_job = 1 ]; then
  start=$(date +%s.%N)
  "$build/bin/vrl" study table1 --quiet --out "$work/study" >/dev/null
  end=$(date +%s.%N)
  "$py" -c "import sys; s=float(sys.argv[2])-float(sys.argv[1]); print(f'main job (vrl study table1) wall {s:.0f} s (goal <= 120 s on a quiet 2-core machine: {\"met\" if s <= 120 else \"NOT met\"})')" "$start" "$end"
else
  echo "main job: not timed (--main-job runs it, about 10 minutes)"
fi
