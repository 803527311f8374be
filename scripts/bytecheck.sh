#!/usr/bin/env bash
# Runs the same learning runs with two vrl binaries and fails unless every run file is byte for
# byte the same: the check a change that must not move any result passes before it lands.
# Usage: scripts/bytecheck.sh OLD_VRL NEW_VRL [--quick]
#   the runs: sim to the stop rule (seeds 1-3), virtual and real (seed 1, 300 trials; 60 with
#   --quick), configs/fast.toml, and the other learners; config.toml is compared too.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { echo "usage: scripts/bytecheck.sh OLD_VRL NEW_VRL [--quick]" >&2; exit 2; }
old=$1 new=$2 n=300
[ "${3:-}" = --quick ] && n=60
for b in "$old" "$new"; do [ -x "$b" ] || { echo "bytecheck: $b is not an executable" >&2; exit 2; }; done
# a binary copied out of its tree finds the data here
export VRL_DATA_DIR=${VRL_DATA_DIR:-$PWD}
work=$(mktemp -d "${TMPDIR:-/tmp}/vrl-bytecheck.XXXXXX")
trap 'rm -rf "$work"' EXIT

runs=("--env sim --seed 1" "--env sim --seed 2" "--env sim --seed 3"
      "--env virtual --seed 1 --max-trials $n" "--env real --seed 1 --max-trials $n"
      "--env real --seed 2 --max-trials $n --config configs/fast.toml"
      "--env real --seed 3 --max-trials 20 --learner lqr" "--env sim --seed 3 --max-trials 40 --learner linear")
status=0
i=0
for r in "${runs[@]}"; do
  for side in old new; do
    bin=$old; [ $side = new ] && bin=$new
    # shellcheck disable=SC2086
    "$bin" learn $r --quiet --out "$work/$side/run$i" >/dev/null
  done
  for f in trials.csv model.vrlm trace.csv config.toml; do
    if ! cmp -s "$work/old/run$i/$f" "$work/new/run$i/$f"; then
      echo "bytecheck: vrl learn $r: $f differs" >&2
      status=1
    fi
  done
  echo "bytecheck: vrl learn $r: $(($(wc -l <"$work/new/run$i/trials.csv") - 1)) trials compared"
  i=$((i + 1))
done
[ $status = 0 ] && echo "bytecheck: every run file is the same"
exit $status
