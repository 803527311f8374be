#!/usr/bin/env bash
# slurm_test.sh fake|cluster VRL: `--engine slurm` builds the same table as the local engine.
#   fake:    sbatch, squeue and scancel are stand-ins that run the array's tasks at once, here;
#            also a task that never reports, the --resume that mends it, and resuming across
#            engines.
#   cluster: a real one-node Slurm cluster on localhost (scripts/slurm-local.sh, as root);
#            exits 77 (skipped) without root, without slurm-wlm and munge, or when the
#            daemons cannot start here (the reason is printed).
set -euo pipefail
mode=$1
vrl=$(realpath "$2")
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vrl-slurm-test.XXXXXX")
cleanup() {
  if [ "$mode" = cluster ]; then VRL_SLURM_DIR=$tmp/cluster bash "$here/../../../scripts/slurm-local.sh" stop || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# table1.json or sweep.json without what differs between runs and engines
same_table() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    for k in ("time", "provenance", "engine"):
        d.pop(k, None)
sys.exit(0 if a == b else 1)
PY
}
# every stage's trials.csv and trace.csv byte for byte, and the first stages' model.vrlm (a later
# stage's model names its initial model's path, which differs between the two folders)
same_runs() {
  (cd "$1/runs" && find . -name trials.csv -o -name trace.csv -o -path "*/seed*/sim/model.vrlm" -o \
    -path "./real_only/*/model.vrlm" -o -path "./virtual_then_real/*/virtual/model.vrlm" | sort) >"$tmp/list"
  [ -s "$tmp/list" ] || fail "no runs in $1"
  while read -r f; do cmp -s "$1/runs/$f" "$2/runs/$f" || fail "$f differs between $1 and $2"; done <"$tmp/list"
}

small=(--max-trials 8 --set run.trace_seconds=1 --quiet)
if [ "$mode" = fake ]; then
  mkdir -p "$tmp/bin"
  # sbatch: runs every task of the array now (but $FAKE_SKIP), each into its --output
  cat >"$tmp/bin/sbatch" <<'SH'
#!/usr/bin/env bash
script=${!#}
range=$(sed -n 's/^#SBATCH --array=0-\([0-9]*\)$/\1/p' "$script")
out=$(sed -n 's/^#SBATCH --output=\(.*\)$/\1/p' "$script")
for i in $(seq 0 "$range"); do
  [ "$i" = "${FAKE_SKIP:-}" ] && continue
  if [ "$i" = 0 ] && [ -n "${FAKE_RUNNING:-}" ]; then
    # task 0 "runs" until the engine's first squeue: its progress file says trial 7
    printf 'sim 7 1.23\n' >"$(dirname "$(dirname "$out")")/status/0.progress"
    printf '%s\n%s\n' "$script" "${out//%a/0}" >"$FAKE_RUNNING"
    continue
  fi
  SLURM_ARRAY_TASK_ID=$i sh "$script" >"${out//%a/$i}" 2>&1 || true
done
echo 42
SH
  # squeue: finishes a task left running by sbatch, then lists nothing
  cat >"$tmp/bin/squeue" <<'SH'
#!/usr/bin/env bash
if [ -n "${FAKE_RUNNING:-}" ] && [ -s "$FAKE_RUNNING" ]; then
  { read -r script; read -r log; } <"$FAKE_RUNNING"
  : >"$FAKE_RUNNING"
  SLURM_ARRAY_TASK_ID=0 sh "$script" >"$log" 2>&1 || true
fi
exit 0
SH
  printf '#!/bin/sh\nexit 0\n' >"$tmp/bin/scancel"
  chmod +x "$tmp/bin/"*
  export PATH="$tmp/bin:$PATH"
  engine=(--engine slurm --slurm-poll 0.05)
else
  if [ "$(id -u)" -ne 0 ] || ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    echo "skipped: needs root, slurm-wlm and munge"; exit 77
  fi
  export VRL_SLURM_DIR=$tmp/cluster VRL_SLURM_PORT=$((20000 + $$ % 20000))
  # a machine where the daemons cannot run (no munge socket, a sandbox) skips, saying why; the
  # engine itself is tested against the stand-ins above either way
  if ! started=$(bash "$here/../../../scripts/slurm-local.sh" start 2>"$tmp/start.err"); then
    echo "skipped: the local cluster did not start: $(cat "$tmp/start.err")"
    tail -n 20 "$tmp"/cluster/logs/*.log 2>/dev/null || true
    exit 77
  fi
  eval "$(grep '^SLURM_CONF=' <<<"$started")"
  export SLURM_CONF
  engine=(--engine slurm --slurm-poll 0.2)
fi

# Table 1, 2 seeds: the same table and the same runs on both engines
"$vrl" study table1 --seeds 2 "${small[@]}" --out "$tmp/local" >/dev/null
"$vrl" study table1 --seeds 2 "${small[@]}" "${engine[@]}" --out "$tmp/slurm" >"$tmp/slurm.out" 2>&1 ||
  { cat "$tmp/slurm.out" "$tmp"/slurm/slurm/1/logs/* 2>/dev/null; fail "the slurm study failed"; }
same_table "$tmp/local/table1.json" "$tmp/slurm/table1.json" || fail "table1.json differs between the engines"
same_runs "$tmp/local" "$tmp/slurm"
grep -q '"engine": "slurm"' "$tmp/slurm/table1.json" || fail "table1.json does not name its engine"
grep -q "slurm: job [0-9]* submitted, 6 tasks" "$tmp/slurm.out" || fail "no job id reported: $(cat "$tmp/slurm.out")"
echo "ok: Table 1 is the same on both engines"
# every task kept its trial in progress for the engine's progress line, whole: "stage trial best"
for f in "$tmp"/slurm/slurm/1/status/[0-9]*.progress; do
  [ -f "$f" ] || fail "no task progress file under $tmp/slurm/slurm/1/status"
  grep -qxE '(sim|virtual|real) [0-9]+ [0-9]+\.[0-9]{2}' "$f" || fail "$f: '$(cat "$f")'"
done
echo "ok: the tasks report their trials"

if [ "$mode" = fake ]; then
  # a task that never reports fails the command, naming the task and its log; the finished
  # chains are kept, and --resume submits only the missing one
  rc=0
  FAKE_SKIP=1 "$vrl" study table1 --seeds 2 "${small[@]}" "${engine[@]}" --out "$tmp/mend" 2>"$tmp/mend.err" || rc=$?
  [ $rc -eq 2 ] || fail "a lost task gave exit $rc"
  grep -q "1 of 6 tasks of job 42 failed" "$tmp/mend.err" || fail "no failed-task message: $(cat "$tmp/mend.err")"
  grep -q "no exit status (killed, timed out or never started); log .*task-1.log" "$tmp/mend.err" ||
    fail "the failed task is not named with its log: $(cat "$tmp/mend.err")"
  "$vrl" study table1 --seeds 2 "${small[@]}" "${engine[@]}" --out "$tmp/mend" --resume >/dev/null 2>&1
  n=$(/usr/bin/python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['chains']))" "$tmp/mend/slurm/2/plan.json")
  [ "$n" = 1 ] || fail "--resume submitted $n chains, not the 1 missing"
  same_table "$tmp/local/table1.json" "$tmp/mend/table1.json" || fail "the mended table differs"
  echo "ok: a lost task is reported and --resume runs only it"

  # a task still running shows its trial in the progress line, from its progress file
  FAKE_RUNNING=$tmp/running "$vrl" study table1 --seeds 1 --max-trials 8 --set run.trace_seconds=1 "${engine[@]}" \
    --out "$tmp/prog" >/dev/null 2>"$tmp/prog.err" || fail "the study with a running task failed: $(cat "$tmp/prog.err")"
  grep -q "t7 best 1s" "$tmp/prog.err" || fail "the running task's trial is not in the progress line: $(cat "$tmp/prog.err")"
  echo "ok: a running task's trial is shown"

  # across engines: seed 1 locally, then seeds 1-2 on slurm with --resume submit only seed 2
  "$vrl" study table1 --seeds 1 "${small[@]}" --out "$tmp/cross" >/dev/null
  "$vrl" study table1 --seeds 2 "${small[@]}" "${engine[@]}" --out "$tmp/cross" --resume >/dev/null 2>&1
  n=$(/usr/bin/python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['chains']))" "$tmp/cross/slurm/1/plan.json")
  [ "$n" = 3 ] || fail "resuming a local study submitted $n chains, not seed 2's 3"
  same_table "$tmp/local/table1.json" "$tmp/cross/table1.json" || fail "the table across engines differs"
  echo "ok: --resume works across engines"

  # a sweep runs through the same runner on either engine
  "$vrl" sweep --set learner.gamma=0.9,0.99 --chain sim,virtual --seeds 1 "${small[@]}" --out "$tmp/sw-local" >/dev/null
  "$vrl" sweep --set learner.gamma=0.9,0.99 --chain sim,virtual --seeds 1 "${small[@]}" "${engine[@]}" \
    --out "$tmp/sw-slurm" >/dev/null 2>&1
  same_table "$tmp/sw-local/sweep.json" "$tmp/sw-slurm/sweep.json" || fail "sweep.json differs between the engines"
  same_runs "$tmp/sw-local" "$tmp/sw-slurm"
  echo "ok: a sweep is the same on both engines"
fi
