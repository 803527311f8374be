#!/usr/bin/env bash
# Builds vrl for other instruction sets (x86-64-v3 with AVX2 and FMA, and this machine's native
# one) beside the baseline build/, runs the same short learning runs with each, and fails unless
# every run file is byte for byte the same. A second check runs the baseline binary with glibc's
# FMA and AVX2 variants of libm switched off (GLIBC_TUNABLES), as on a CPU without them: the sim
# run, vrl's own arithmetic alone, must not change; a difference in the virtual or real run,
# which go through MuJoCo's own calls to glibc's libm, is reported and fails only with
# --strict-libm (docs/performance.md).
# Usage: scripts/portability-check.sh [--strict-libm] [MARCH ...]   (default: x86-64-v3 native)
set -euo pipefail
cd "$(dirname "$0")/.."
strict_libm=0
if [ "${1:-}" = --strict-libm ]; then strict_libm=1; shift; fi
marches=("$@")
[ ${#marches[@]} -gt 0 ] || marches=(x86-64-v3 native)
work=$(mktemp -d "${TMPDIR:-/tmp}/vrl-portability.XXXXXX")
trap 'rm -rf "$work"' EXIT

# the runs: every environment, short enough for CI, long enough to grow a basis of ~100 units;
# then the other learners (the model-based one's fit and Riccati iteration, the linear search)
runs=("sim --max-trials 300" "virtual --max-trials 60" "real --max-trials 60"
      "sim --max-trials 20 --learner lqr" "real --max-trials 10 --learner lqr" "sim --max-trials 40 --learner linear")

run_all() {  # binary, folder, [env prefix]
  local bin=$1 dir=$2; shift 2
  local i=0
  for r in "${runs[@]}"; do
    # shellcheck disable=SC2086
    env "$@" "$bin" learn --env $r --seed 3 --quiet --out "$dir/run$i" >/dev/null
    i=$((i + 1))
  done
}

compare() {  # folder a, folder b, label
  local a=$1 b=$2 label=$3 bad=0
  for d in "$a"/run*; do
    for f in trials.csv model.vrlm trace.csv config.toml; do
      if ! cmp -s "$d/$f" "$b/$(basename "$d")/$f"; then
        echo "portability: $label: $(basename "$d")/$f differs" >&2
        bad=1
      fi
    done
  done
  return $bad
}

base=${VRL_BUILD_DIR:-build}
[ -x "$base/bin/vrl" ] || bash scripts/build.sh
run_all "$base/bin/vrl" "$work/base"
status=0
for m in "${marches[@]}"; do
  # a build for an ISA this CPU lacks cannot run here
  if [ "$m" = x86-64-v3 ] && ! grep -qw avx2 /proc/cpuinfo; then
    echo "portability: this CPU has no AVX2; -march=$m skipped"
    continue
  fi
  VRL_BUILD_DIR="build-$m" bash scripts/build.sh -DVRL_MARCH="$m" -DVRL_BUILD_TESTS=OFF -DVRL_BUILD_BENCH=OFF -DVRL_PYTHON=OFF >"$work/build-$m.log" || {
    cat "$work/build-$m.log" >&2
    exit 1
  }
  run_all "build-$m/bin/vrl" "$work/$m"
  if compare "$work/base" "$work/$m" "-march=$m"; then
    echo "portability: -march=$m gives the same run files as the baseline build"
  else
    status=1
  fi
done
run_all "$base/bin/vrl" "$work/nofma" GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F
# run0 (sim) is vrl's own arithmetic alone and must not change; the virtual and real runs
# also go through MuJoCo, whose own calls to glibc's sin, cos, exp ... vrl cannot replace
mkdir -p "$work/base-sim" "$work/nofma-sim" "$work/base-mj" "$work/nofma-mj"
ln -s "$work/base/run0" "$work/base-sim/run0"; ln -s "$work/nofma/run0" "$work/nofma-sim/run0"
for i in 1 2; do ln -s "$work/base/run$i" "$work/base-mj/run$i"; ln -s "$work/nofma/run$i" "$work/nofma-mj/run$i"; done
if compare "$work/base-sim" "$work/nofma-sim" "libm without FMA/AVX2, sim"; then
  echo "portability: glibc's non-FMA libm gives the same sim run files (vrl's own arithmetic)"
else
  status=1
fi
if compare "$work/base-mj" "$work/nofma-mj" "libm without FMA/AVX2, with MuJoCo"; then
  echo "portability: glibc's non-FMA libm gives the same virtual and real run files"
elif [ $strict_libm = 1 ]; then
  status=1
else
  echo "portability: glibc's non-FMA libm gives other virtual or real run files (MuJoCo's own libm calls; docs/performance.md)"
fi
exit $status
