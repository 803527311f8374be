#!/usr/bin/env bash
# fit_servo.sh VRL: vrl fit-servo from the outside. A learning run in virtual space on a 12 Hz,
# 0.6, 8 ms servo is fitted back; the fragment is a config vrl config and vrl learn read; an
# existing --out is kept unless --force; a folder that is no run is refused.
set -u
vrl=$1
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vrl-fit-servo-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# run CMD..., keeping its exit code in rc, its stdout in out and its stderr in err
run() { out=$("$@" 2>"$tmp/err"); rc=$?; err=$(cat "$tmp/err"); }
# VALUE LO HI: LO <= VALUE <= HI
within() { awk -v v="$1" -v lo="$2" -v hi="$3" 'BEGIN { exit !(v >= lo && v <= hi) }'; }

# one long, lively trial (see servo_fit_test.cpp, record()): a pendulum too long to fall soon,
# exploration from the start, moves of up to 5 cm
run "$vrl" learn --env virtual --max-trials 1 --quiet --set servo.bandwidth_hz=12 --set servo.damping_ratio=0.6 \
  --set servo.command_delay_s=0.008 --set pendulum.length_m=100 --set failure.theta_max_deg=89 \
  --set reward.alive=-0.1 --set learner.u_max_m=0.05 --set run.success_steps=3000 --out "$tmp/run"
[ $rc -eq 0 ] || fail "learn: $rc $err"

run "$vrl" fit-servo "$tmp/run" --out "$tmp/servo.toml"
[ $rc -eq 0 ] || fail "fit-servo: $rc $err"
echo "$out"
grep -q "servo.command_delay_s = 0.008 s (8 physics steps of 0.001 s)" <<<"$out" || fail "delay: $out"
grep -qE "RMS residual [0-9.]+ mm over [0-9]+ samples" <<<"$out" || fail "no residual: $out"
grep -q "wrote $tmp/servo.toml" <<<"$out" || fail "no file named: $out"
bw=$(sed -n 's/^bandwidth_hz = \([0-9.]*\).*/\1/p' "$tmp/servo.toml")
z=$(sed -n 's/^damping_ratio = \([0-9.]*\).*/\1/p' "$tmp/servo.toml")
within "$bw" 10.8 13.2 || fail "bandwidth $bw not within 10 % of 12 Hz"
within "$z" 0.54 0.66 || fail "damping $z not within 10 % of 0.6"

# the fragment is a config: read as one, and a run on it
run "$vrl" config --config "$tmp/servo.toml"
[ $rc -eq 0 ] || fail "config: $rc $err"
grep -q "^command_delay_s = 0.008$" <<<"$out" || fail "config does not show the fitted delay"
grep -q "^bandwidth_hz = $bw$" <<<"$out" || fail "config does not show the fitted bandwidth $bw"
run "$vrl" learn --env virtual --config "$tmp/servo.toml" --max-trials 1 --quiet --out "$tmp/first"
[ $rc -eq 0 ] || fail "learn --config servo.toml: $rc $err"

# an existing --out is kept unless --force
cp "$tmp/servo.toml" "$tmp/kept.toml"
run "$vrl" fit-servo "$tmp/run" --out "$tmp/servo.toml"
[ $rc -eq 2 ] || fail "a second fit onto the file: exit $rc"
grep -q "vrl: error: --out '$tmp/servo.toml' already exists; pass --force to replace it" <<<"$err" || fail "message: $err"
cmp -s "$tmp/servo.toml" "$tmp/kept.toml" || fail "the refused fit changed the file"
run "$vrl" fit-servo "$tmp/run" --out "$tmp/servo.toml" --force
[ $rc -eq 0 ] || fail "--force: $rc $err"

# a folder that is no run, and a run without a servo to fit
run "$vrl" fit-servo "$tmp" --out "$tmp/x.toml"
[ $rc -eq 2 ] && grep -q "config.toml' not found: fit-servo needs the folder of a vrl learn run" <<<"$err" || fail "no run: $rc $err"
run "$vrl" learn --env sim --max-trials 1 --quiet --out "$tmp/sim"
run "$vrl" fit-servo "$tmp/sim" --out "$tmp/x.toml"
[ $rc -eq 2 ] && grep -q 'run.env is "sim", the ideal arm, which has no servo to fit' <<<"$err" || fail "sim: $rc $err"
[ ! -e "$tmp/x.toml" ] || fail "a refused fit wrote its --out"
echo "ok"
