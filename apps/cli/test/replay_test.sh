#!/usr/bin/env bash
# replay_test.sh CASE VRL: vrl learn --record-io / vrl up --record-io, then vrl replay, which runs
# the learner again on the record with no world and must give the recorded run's files.
#   embedded   sim, then virtual and real from the model before: each replay byte for byte
#   networked  the virtual and the real stage across processes (vrl up), the same
#   crash      a run killed mid-trial: the replay gives its whole trials, row for row
#   damage     a damaged record, a folder without one, --out the recorded folder: clear errors
#   audit      a finished run's files missing, a record of another version or config hash, trials
#              appended past the run's end: said, and a missing file fails the replay
set -u
case_=$1 vrl=$2
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vrl-replay-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# replays run folder $1 into $1-replay and checks the three files are the recorded ones
replays_same() {
  local out
  out=$("$vrl" replay "$1" --out "$1-replay" --quiet 2>&1) || fail "vrl replay $1: exit $?: $out"
  for f in trials.csv model.vrlm trace.csv; do
    cmp -s "$1/$f" "$1-replay/$f" || fail "$1: the replay's $f differs"
    grep -q "$f *byte for byte the recorded run's" <<<"$out" || fail "$1: replay did not report $f: $out"
  done
  [ "$(wc -l <"$1/trials.csv")" -gt 1 ] || fail "$1: no trials recorded"
}

case $case_ in
embedded)
  "$vrl" learn --env sim --seed 2 --max-trials 40 --quiet --record-io --out "$tmp/sim" >/dev/null || fail "sim run"
  replays_same "$tmp/sim"
  for env in virtual real; do
    "$vrl" learn --env $env --init "$tmp/sim/model.vrlm" --seed 3 --max-trials 4 --quiet --record-io \
      --out "$tmp/$env" >/dev/null 2>&1 || fail "$env run"
    replays_same "$tmp/$env"
  done
  # recording changes nothing of the run itself
  "$vrl" learn --env real --init "$tmp/sim/model.vrlm" --seed 3 --max-trials 4 --quiet --out "$tmp/real-plain" >/dev/null 2>&1
  for f in trials.csv trace.csv; do cmp -s "$tmp/real/$f" "$tmp/real-plain/$f" || fail "--record-io changed $f"; done
  ;;
networked)
  "$vrl" learn --env sim --seed 2 --max-trials 40 --quiet --out "$tmp/sim" >/dev/null || fail "sim run"
  for env in virtual real; do
    timeout 300 "$vrl" up --env $env --init "$tmp/sim/model.vrlm" --seed 3 --max-trials 4 --quiet --record-io \
      --out "$tmp/up-$env" >"$tmp/up-$env.log" 2>&1 || fail "vrl up --env $env: $(tail -5 "$tmp/up-$env.log")"
    replays_same "$tmp/up-$env"
  done
  ;;
crash)
  d=$tmp/run
  "$vrl" learn --env sim --seed 4 --max-trials 100000 --quiet --record-io --out "$d" >/dev/null 2>&1 &
  pid=$!
  # killed once 30 trials are in, wherever the run then is
  for _ in $(seq 600); do
    [ -f "$d/trials.csv" ] && [ "$(wc -l <"$d/trials.csv")" -gt 30 ] && break
    sleep 0.05
  done
  kill -9 $pid; wait $pid 2>/dev/null
  [ ! -f "$d/summary.json" ] || fail "the run finished before it was killed"
  out=$("$vrl" replay "$d" --out "$tmp/replay" 2>&1) || fail "replay of a killed run: exit $?: $out"
  grep -q "its trials.csv begins with the replay's, row for row" <<<"$out" || fail "message: $out"
  [ "$(wc -l <"$tmp/replay/trials.csv")" -gt 30 ] || fail "the replay lost whole trials: $(wc -l <"$tmp/replay/trials.csv") rows"
  ;;
damage)
  "$vrl" learn --env sim --seed 2 --max-trials 10 --quiet --record-io --out "$tmp/r" >/dev/null || fail "run"
  out=$("$vrl" replay "$tmp/r" --out "$tmp/r" 2>&1); rc=$?
  [ $rc -eq 2 ] && grep -q "is the recorded run's own folder" <<<"$out" || fail "--out the recorded folder: $rc $out"
  mkdir "$tmp/empty"
  out=$("$vrl" replay "$tmp/empty" --out "$tmp/x" 2>&1); rc=$?
  [ $rc -eq 2 ] && grep -q "holds no io.vrlrec: record a run with vrl learn --record-io" <<<"$out" || fail "no record: $rc $out"
  # one byte of the first trial's events flipped: not a crash's torn end, an error naming the trial
  size=$(stat -c %s "$tmp/r/io.vrlrec")
  at=$(grep -oba TRIA "$tmp/r/io.vrlrec" | head -1 | cut -d: -f1)
  printf '\x55' | dd of="$tmp/r/io.vrlrec" bs=1 seek=$((at + 60)) conv=notrunc status=none
  [ "$(stat -c %s "$tmp/r/io.vrlrec")" -eq "$size" ] || fail "the test damaged the size"
  out=$("$vrl" replay "$tmp/r" --out "$tmp/y" 2>&1); rc=$?
  [ $rc -eq 2 ] && grep -q "io.vrlrec': trial 1 is corrupted (checksum mismatch)" <<<"$out" || fail "damaged record: $rc $out"
  ;;
audit)
  # a finished run's files missing: the replay says what it compared and does not pass
  "$vrl" learn --env sim --seed 2 --max-trials 10 --quiet --record-io --out "$tmp/r" >/dev/null || fail "run"
  cp -r "$tmp/r" "$tmp/r2"
  rm "$tmp/r2/trials.csv" "$tmp/r2/model.vrlm"
  out=$("$vrl" replay "$tmp/r2" --out "$tmp/a" --quiet 2>&1); rc=$?
  [ $rc -eq 2 ] || fail "replay beside a missing trials.csv and model.vrlm: exit $rc: $out"
  grep -q "trials.csv *MISSING from the recorded run: not compared" <<<"$out" || fail "no word of trials.csv: $out"
  grep -q "compared trace.csv with the recorded run's" <<<"$out" || fail "not said what it compared: $out"
  grep -q "has a summary.json but no trials.csv or model.vrlm" <<<"$out" || fail "message: $out"
  # a record another vrl wrote, or whose config hash is not its config's: replayed, with a warning
  /usr/bin/python3 - "$tmp/r/io.vrlrec" <<'PY' || fail "rewriting the record's description"
import json, struct, sys
p = sys.argv[1]
b = open(p, "rb").read()
at = 8 + 4
n, = struct.unpack_from("<I", b, at); at += 4 + n      # environment
at += 8 + 4                                            # control period, steps per decision
meta_at = at
n, = struct.unpack_from("<I", b, at); meta = json.loads(b[at + 4:at + 4 + n]); at += 4 + n
meta_end = at
n, = struct.unpack_from("<I", b, at); at += 4 + n      # attachment
rest = b[at + 8:]
meta["provenance"]["version"] = "0.0.0-other"
meta["config_hash"] = "fnv1a64:0000000000000000"
m = json.dumps(meta).encode()
head = b[:meta_at] + struct.pack("<I", len(m)) + m + b[meta_end:at]
h = 1469598103934665603
for c in head:
    h = ((h ^ c) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
open(p, "wb").write(head + struct.pack("<Q", h) + rest)
PY
  out=$("$vrl" replay "$tmp/r" --out "$tmp/b" --quiet 2>&1); rc=$?
  [ $rc -eq 0 ] || fail "replay of a relabelled record: exit $rc: $out"
  grep -q "vrl: warning: record '.*io.vrlrec' was written by vrl 0.0.0-other, this is vrl " <<<"$out" || fail "no version warning: $out"
  grep -q "vrl: warning: record '.*io.vrlrec': its config hash fnv1a64:0000000000000000 is not its config's" <<<"$out" ||
    fail "no hash warning: $out"
  # trials appended past the run's end (a 12-trial run's trials behind a 10-trial run's header):
  # the learner stops at its cap, and the replay says what it did not replay
  "$vrl" learn --env sim --seed 2 --max-trials 12 --quiet --record-io --out "$tmp/long" >/dev/null || fail "long run"
  "$vrl" learn --env sim --seed 2 --max-trials 10 --quiet --record-io --out "$tmp/r3" >/dev/null || fail "short run"
  /usr/bin/python3 - "$tmp/r3/io.vrlrec" "$tmp/long/io.vrlrec" <<'PY' || fail "appending trials to the record"
import struct, sys
def header_end(b):
    at = 8 + 4
    n, = struct.unpack_from("<I", b, at); at += 4 + n  # environment
    at += 8 + 4                                        # control period, steps per decision
    n, = struct.unpack_from("<I", b, at); at += 4 + n  # description
    n, = struct.unpack_from("<I", b, at); at += 4 + n  # attachment
    return at + 8                                      # the header's checksum
short, long_ = (open(p, "rb").read() for p in sys.argv[1:3])
open(sys.argv[1], "wb").write(short[:header_end(short)] + long_[header_end(long_):])
PY
  out=$("$vrl" replay "$tmp/r3" --out "$tmp/c" --quiet 2>&1); rc=$?
  [ $rc -eq 0 ] || fail "replay of a record with appended trials: exit $rc: $out"
  grep -q "vrl: warning: record '.*io.vrlrec' holds 2 trials past the run's end (the learner stopped after trial 10" \
    <<<"$out" || fail "no word of the appended trials: $out"
  grep -q "trials.csv *byte for byte the recorded run's" <<<"$out" || fail "the first 10 trials: $out"
  # a whole record draws no such warning
  out=$("$vrl" replay "$tmp/long" --out "$tmp/d" --quiet 2>&1) || fail "replay of the long run: $out"
  ! grep -q "warning" <<<"$out" || fail "a warning for a whole record: $out"
  ;;
*) fail "unknown case $case_" ;;
esac
echo "ok: $case_"
