#!/usr/bin/env bash
# Runs the test suite many times to find flaky tests: N times in a row, then N times as two
# copies at once (each copy from its own build folder, sharing the machine, /tmp and the
# loopback ports, as two people running the suite on one machine would), and prints
# "N passed, M failed" over all the runs. The logs of failed runs are kept.
#
#   bash scripts/stress-tests.sh [N] [--serial | --parallel] [-R REGEX] [--no-build]
#
#   N           runs of each kind (default 10)
#   --serial    only the runs in a row; --parallel: only the two-copies-at-once rounds
#   -R REGEX    only the tests that ctest -R selects (e.g. 'viewer|LiveView|StudyView')
#   --no-build  use the build folders as they are
#
# The copies build into build/ and build-stress/ ($VRL_BUILD_DIR and $VRL_STRESS_BUILD_DIR);
# logs go to build-stress-logs/. Every run is `ctest -j$(nproc) --timeout 600`, as
# scripts/test.sh runs it.
set -euo pipefail
cd "$(dirname "$0")/.."

n=10
mode=both
filter=()
build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --serial) mode=serial ;;
    --parallel) mode=parallel ;;
    -R) filter=(-R "$2"); shift ;;
    --no-build) build=0 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *)
      if [[ "$1" =~ ^[0-9]+$ ]] && [ "$1" -gt 0 ]; then n=$1
      else echo "stress-tests.sh: unknown argument '$1' (try --help)" >&2; exit 2; fi ;;
  esac
  shift
done

dir_a=${VRL_BUILD_DIR:-build}
dir_b=${VRL_STRESS_BUILD_DIR:-build-stress}
logs=build-stress-logs
mkdir -p "$logs"
[ "$build" = 1 ] && bash scripts/setup.sh
if [ "$build" = 1 ]; then
  VRL_BUILD_DIR=$dir_a bash scripts/build.sh
  [ "$mode" != serial ] && VRL_BUILD_DIR=$dir_b bash scripts/build.sh
fi

passed=0
failed=0
failures=()
# one whole run of the suite in build folder $1, logged to $2; its result is ctest's
run_suite() {
  (cd "$1" && ctest --output-on-failure -j"$(nproc)" --timeout 600 "${filter[@]}") >"$2" 2>&1
}
# counts a run and keeps the log of a failed one
tally() {
  local rc=$1 log=$2
  if [ "$rc" = 0 ]; then
    passed=$((passed + 1))
    rm -f "$log"
  else
    failed=$((failed + 1))
    failures+=("$log: $(grep -E '^[[:space:]]*[0-9]+ - ' "$log" | sed 's/^[[:space:]]*[0-9]* - //' | tr '\n' ' ')")
  fi
  echo "  $(basename "$log" .log): $([ "$rc" = 0 ] && echo passed || echo FAILED)"
}

if [ "$mode" != parallel ]; then
  echo "== $n runs in a row ($dir_a)"
  for i in $(seq "$n"); do
    rc=0
    run_suite "$dir_a" "$logs/serial-$i.log" || rc=$?
    tally "$rc" "$logs/serial-$i.log"
  done
fi

if [ "$mode" != serial ]; then
  echo "== $n rounds of two copies at once ($dir_a and $dir_b)"
  for i in $(seq "$n"); do
    run_suite "$dir_a" "$logs/parallel-$i-a.log" & pa=$!
    run_suite "$dir_b" "$logs/parallel-$i-b.log" & pb=$!
    ra=0; rb=0
    wait "$pa" || ra=$?
    wait "$pb" || rb=$?
    tally "$ra" "$logs/parallel-$i-a.log"
    tally "$rb" "$logs/parallel-$i-b.log"
  done
fi

for f in "${failures[@]}"; do echo "failed: $f"; done
echo "stress: $passed passed, $failed failed"
[ "$failed" = 0 ]
