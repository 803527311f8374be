#!/usr/bin/env bash
# Table 1 for every learner vrl has, from one command (issue 25): for each learner a resumable
# `vrl study table1 --learner NAME` under OUT/NAME, then OUT/peers.md and OUT/peers.json with,
# per learner and condition, the real task's trials (each seed, median, range), the first
# stages' trials and simulated time, and the wall time of the runs. Stopped or crashed, the same
# command again reuses every finished stage.
# Usage: scripts/peers.sh [--out DIR] [--seeds N] [--max-trials N] [--learners a,b,...]
#                         [--config FILE] [--set KEY=VALUE ...] [--vrl PATH]
#   the quick form, for tests: --seeds 1 --max-trials 50
# Only vrl's own learners (vrl learn --list-learners): Stable-Baselines3's SAC and PPO are not
# here yet (docs/results.md, "Other learners").
set -euo pipefail
cd "$(dirname "$0")/.."
out=runs/peers seeds=5 max_trials="" learners="" config="" vrl=build/bin/vrl
sets=()
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --max-trials) max_trials=$2; shift 2 ;;
    --learners) learners=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --vrl) vrl=$2; shift 2 ;;
    *) echo "peers: unknown argument '$1' (see the usage at the top of scripts/peers.sh)" >&2; exit 2 ;;
  esac
done
[ -x "$vrl" ] || { echo "peers: $vrl is not an executable (build first, or --vrl PATH)" >&2; exit 2; }
known=$("$vrl" learn --list-learners)
[ -n "$learners" ] || learners=$(echo "$known" | paste -sd, -)
IFS=, read -r -a list <<<"$learners"
for l in "${list[@]}"; do
  grep -qx -- "$l" <<<"$known" || { echo "peers: unknown learner '$l' (vrl learn --list-learners: $(echo "$known" | paste -sd' ' -))" >&2; exit 2; }
done
mkdir -p "$out"

for l in "${list[@]}"; do
  args=(study table1 --learner "$l" --seeds "$seeds" --out "$out/$l" --quiet)
  [ -z "$max_trials" ] || args+=(--max-trials "$max_trials")
  [ -z "$config" ] || args+=(--config "$config")
  args+=("${sets[@]}")
  # a folder from an earlier, stopped run of this command: reuse its finished stages
  [ ! -e "$out/$l" ] || args+=(--resume)
  echo "peers: $l: vrl ${args[*]}"
  rc=0
  "$vrl" "${args[@]}" >"$out/$l.log" 2>&1 || rc=$?
  # exit 3 is a study whose stage aborted: its table says so, and the others still run
  if [ $rc -ne 0 ] && [ $rc -ne 3 ]; then
    echo "peers: $l: vrl study failed (exit $rc); its log is $out/$l.log" >&2
    tail -3 "$out/$l.log" >&2
    exit 1
  fi
done

/usr/bin/python3 - "$out" "${list[@]}" <<'EOF'
import json, os, statistics, sys, tomllib
out, learners = sys.argv[1], sys.argv[2:]
rows, data = [], {}
names = {"real_only": "real only", "sim_then_real": "simulation, then real",
         "virtual_then_real": "virtual space, then real"}
def spread(v):
    return f"**{statistics.median(v):g}** ({min(v)}–{max(v)})" if v else "—"
for l in learners:
    study = os.path.join(out, l)
    t = json.load(open(os.path.join(study, "table1.json")))
    with open(os.path.join(study, "config.toml"), "rb") as f:
        dt = tomllib.load(f)["timing"]["control_dt_s"]
    cap = t.get("trial_cap")
    walls = {}
    for s in t["time"]["stages"]:
        walls.setdefault(s["condition"], []).append(s)
    data[l] = {"trial_cap": cap, "conditions": []}
    for c in t["conditions"]:
        stages = walls.get(c["name"], [])
        first = [s for s in stages if s["stage"] != "real"]
        capped = [not r for r in c.get("reached", [])]
        entry = {"condition": c["name"], "real_trials": c["trials"], "reached": c.get("reached"),
                 "aborted": c.get("aborted", []),
                 "first_stage_trials": c.get("first_stage_trials", []),
                 "first_stage_sim_time_s": [round(s["steps"] * dt, 1) for s in first],
                 "wall_s": [round(sum(s["wall_s"] for s in stages if s["seed"] == seed), 1)
                            for seed in sorted({s["seed"] for s in stages})]}
        data[l]["conditions"].append(entry)
        mark = " (some seeds at the cap)" if any(capped) else ""
        rows.append(f"| {l} | {names.get(c['name'], c['name'])} | {', '.join(map(str, c['trials']))} | "
                    f"{spread(c['trials'])}{mark} | {spread(entry['first_stage_trials'])} | "
                    f"{spread(entry['first_stage_sim_time_s'])} | {spread(entry['wall_s'])} |")
with open(os.path.join(out, "peers.json"), "w") as f:
    json.dump(data, f, indent=2)
    f.write("\n")
with open(os.path.join(out, "peers.md"), "w") as f:
    f.write("# Table 1 for every learner (scripts/peers.sh)\n\n")
    f.write("| learner | condition | real trials by seed | median (range) | first stage: trials | "
            "first stage: simulated s | wall s per chain |\n|---|---|---|---|---|---|---|\n")
    f.write("\n".join(rows) + "\n")
print(open(os.path.join(out, "peers.md")).read(), end="")
EOF
