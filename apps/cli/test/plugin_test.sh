#!/usr/bin/env bash
# plugin_test.sh VRL PLUGIN: vrl learn --hardware-plugin from the outside. The test lab's plugin
# (its arm forwards to the stand-in) writes the stand-ins' run files byte for byte, and
# summary.json names the library and its hash; vrl study runs the stages the plugin builds on it.
set -u
vrl=$1
plugin=$2
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vrl-plugin-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
run() { out=$("$@" 2>"$tmp/err"); rc=$?; err=$(cat "$tmp/err"); }

for env in virtual real; do
  run "$vrl" learn --env $env --seed 8 --max-trials 3 --quiet --out "$tmp/standins-$env"
  [ $rc -eq 0 ] || fail "learn --env $env: $rc $err"
  run "$vrl" learn --env $env --seed 8 --max-trials 3 --quiet --hardware-plugin "$plugin" --out "$tmp/plugin-$env"
  [ $rc -eq 0 ] || fail "learn --env $env --hardware-plugin: $rc $err"
  for f in trials.csv model.vrlm trace.csv config.toml; do
    cmp -s "$tmp/standins-$env/$f" "$tmp/plugin-$env/$f" || fail "$env: $f differs from the stand-ins' run"
  done
  grep -q '"hardware_plugin"' "$tmp/plugin-$env/summary.json" || fail "$env: summary.json does not name the plugin"
  grep -q '"name": "vrl test lab"' "$tmp/plugin-$env/summary.json" || fail "$env: summary.json lacks the plugin's name"
  grep -qE '"fnv1a64": "[0-9a-f]{16}"' "$tmp/plugin-$env/summary.json" || fail "$env: summary.json lacks the library's hash"
  ! grep -q '"hardware_plugin"' "$tmp/standins-$env/summary.json" || fail "$env: a run without a plugin names one"
done
# the stage the plugin does not build is refused before anything is written
run "$vrl" learn --env sim --max-trials 1 --quiet --hardware-plugin "$plugin" --out "$tmp/sim"
[ $rc -ne 0 ] || fail "the sim stage from the lab's plugin ran"
grep -q "does not build the sim stage" <<<"$err" || fail "sim: $err"
[ ! -e "$tmp/sim" ] || fail "a refused plugin left $tmp/sim behind"
# a study: the stages the plugin builds (virtual, real) run on it, the simulation on vrl's own,
# with the stand-ins' numbers stage by stage
# the same relative --out for both: a model names the model it started from by its path
mkdir -p "$tmp/standins" "$tmp/plugin"
cd "$tmp/standins" && run "$vrl" study table1 --seeds 1 --max-trials 20 --quiet --out study
[ $rc -eq 0 ] || fail "study: $rc $err"
cd "$tmp/plugin" && run "$vrl" study table1 --seeds 1 --max-trials 20 --quiet --hardware-plugin "$plugin" --out study
[ $rc -eq 0 ] || fail "study --hardware-plugin: $rc $err"
cd "$tmp"
cmp -s standins/study/table1.csv plugin/study/table1.csv || fail "study: table1.csv differs"
n=0
for f in $(cd standins/study/runs && find . -name trials.csv -o -name model.vrlm -o -name trace.csv); do
  cmp -s "standins/study/runs/$f" "plugin/study/runs/$f" || fail "study: $f differs"
  n=$((n + 1))
done
[ $n -ge 15 ] || fail "study: only $n run files compared"
for s in plugin/study/runs/*/seed1/*; do
  case $(basename "$s") in
    sim) ! grep -q '"hardware_plugin"' "$s/summary.json" || fail "study: the sim stage names the plugin" ;;
    *) grep -q '"name": "vrl test lab"' "$s/summary.json" || fail "study: $s does not name the plugin" ;;
  esac
done
# one set of hardware: no parallel chains, no cluster
run "$vrl" study table1 --seeds 1 --jobs 2 --hardware-plugin "$plugin" --out "$tmp/study-jobs"
grep -q -- "--hardware-plugin runs the chains one at a time (one set of hardware): --jobs 2 cannot apply" <<<"$err" \
  || fail "study --jobs 2: $err"
run "$vrl" study table1 --seeds 1 --engine slurm --hardware-plugin "$plugin" --out "$tmp/study-slurm"
grep -q -- "--hardware-plugin runs with --engine local only" <<<"$err" || fail "study --engine slurm: $err"
echo "ok"
