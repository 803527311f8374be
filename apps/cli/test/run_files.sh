#!/usr/bin/env bash
# run_files.sh CASE VRL: a run folder's files from the outside, through the vrl command: one run
# per folder, write failures (a file size limit stands for a full disk), keys never overwritten.
set -u
case_=$1 vrl=$2
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vrl-run-files-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# run CMD..., keeping its exit code in rc and its stderr in err
run() { err=$("$@" 2>&1 >/dev/null); rc=$?; }
# CMD... under a file size limit of $1 KiB; SIGXFSZ ignored, so that writes past it fail (EFBIG)
limited() { local kb=$1; shift; bash -c 'ulimit -f "$0"; trap "" XFSZ; exec "$@"' "$kb" "$@"; }
# every line of a trials.csv is a whole row and the file ends with a newline
whole_rows() {
  [ -z "$(tail -c 1 "$1")" ] || fail "$1 ends inside a row: $(tail -c 40 "$1")"
  awk -F, 'NF != 7 { bad = 1; print "bad row " NR ": " $0 } END { exit bad }' "$1" || fail "$1 has a broken row"
}

# waits (up to 60 s) until a vrl process holds the folder $1
wait_for_lock() {
  local i
  for ((i = 0; i < 600; i++)); do
    [ -s "$1/.vrl-lock" ] && return 0
    sleep 0.1
  done
  fail "no process took $1 within 60 s"
}

case $case_ in
learn_out_reuse)
  d=$tmp/run
  run "$vrl" learn --max-trials 2 --quiet --out "$d"; [ $rc -eq 0 ] || fail "first run: $rc $err"
  run "$vrl" learn --max-trials 2 --quiet --out "$d"
  [ $rc -eq 2 ] || fail "a second run into the folder: exit $rc"
  grep -q "output folder '$d' already holds files.*--force" <<<"$err" || fail "message: $err"
  echo mine >"$d/notes.txt"
  run "$vrl" learn --max-trials 2 --quiet --force --out "$d"
  [ $rc -eq 2 ] || fail "--force beside a user's file: exit $rc"
  grep -q "notes.txt.*nothing was removed" <<<"$err" || fail "message: $err"
  [ -f "$d/notes.txt" ] && [ -f "$d/summary.json" ] || fail "--force removed something it refused"
  rm "$d/notes.txt"
  run "$vrl" learn --max-trials 3 --quiet --force --out "$d"; [ $rc -eq 0 ] || fail "--force: $rc $err"
  grep -q '"trials": 3' "$d/summary.json" || fail "--force did not replace the run"
  run "$vrl" learn --max-trials 1 --quiet --force --init "$d/model.vrlm" --out "$d"
  [ $rc -eq 2 ] && grep -q "is in --out" <<<"$err" || fail "--init inside a forced --out: $rc $err"
  ;;
learn_disk_full)
  d=$tmp/run
  mkdir -p "$d"
  run limited 8 "$vrl" learn --max-trials 3000 --quiet --out "$d"
  [ $rc -eq 2 ] || fail "expected exit 2 when a write fails, got $rc: $err"
  grep -qE "vrl: error: writing '$d/[a-z.]+' failed: File too large" <<<"$err" || fail "message: $err"
  whole_rows "$d/trials.csv"
  [ ! -e "$d/summary.json" ] || fail "a summary of a run that did not end: $(cat "$d/summary.json")"
  ;;
study_out_reuse)
  d=$tmp/study
  run "$vrl" study table1 --seeds 1 --max-trials 1 --quiet --out "$d"; [ $rc -eq 0 ] || fail "first: $rc $err"
  run "$vrl" study table1 --seeds 1 --max-trials 1 --quiet --out "$d"
  [ $rc -eq 2 ] && grep -q "already holds files: pass --resume .* or --force" <<<"$err" || fail "reuse: $rc $err"
  run "$vrl" study table1 --seeds 1 --max-trials 1 --quiet --resume --out "$d"; [ $rc -eq 0 ] || fail "--resume: $rc $err"
  run "$vrl" study table1 --seeds 1 --max-trials 1 --quiet --force --out "$d"; [ $rc -eq 0 ] || fail "--force: $rc $err"
  run "$vrl" study table1 --seeds 1 --max-trials 1 --quiet --force --resume --out "$d"
  [ $rc -eq 2 ] || fail "--force with --resume: $rc $err"
  ;;
study_disk_full)
  # table1.json, which holds every stage's times and the provenance (3.8 KB with two seeds), is
  # the largest file vrl itself writes in a one-trial study (config.toml: 2.1 KB, a trace under
  # 3 KB): it fails, and the study says so
  d=$tmp/study
  run limited 3 "$vrl" study table1 --seeds 2 --max-trials 1 --quiet --out "$d"
  [ $rc -eq 2 ] || fail "expected exit 2 when a write fails, got $rc: $err"
  grep -qE "writing '$d/table1.json' failed: File too large" <<<"$err" || fail "message: $err"
  [ ! -e "$d/table1.json" ] || fail "a table1.json of $(stat -c %s "$d/table1.json") bytes"
  [ ! -e "$d/index.md" ] || fail "an index.md written after the table failed"
  ;;
up_reused_out)
  # vrl up and vrl node learner keep one run per folder, as vrl learn does
  d=$tmp/up
  run "$vrl" up --env virtual --max-trials 1 --quiet --out "$d"; [ $rc -eq 0 ] || fail "first up: $rc $err"
  before=$(cat "$d/trials.csv")
  run "$vrl" up --env virtual --max-trials 1 --quiet --out "$d"
  [ $rc -eq 2 ] && grep -q "a second run would mix its files with the first's" <<<"$err" || fail "second up: $rc $err"
  [ "$(cat "$d/trials.csv")" = "$before" ] || fail "the refused up touched trials.csv"
  run "$vrl" node learner --env virtual --max-trials 1 --out "$d"
  [ $rc -eq 2 ] && grep -q "a second run would mix" <<<"$err" || fail "node learner into a used folder: $rc $err"
  run "$vrl" up --env virtual --max-trials 1 --quiet --force --out "$d"; [ $rc -eq 0 ] || fail "up --force: $rc $err"
  [ -s "$d/summary.json" ] && [ -s "$d/net.json" ] || fail "up --force left no run"
  # --curve's keys are vrl's own files too: --force replaces such a run, but not a user's key
  run "$vrl" up --env virtual --max-trials 1 --quiet --force --curve --out "$d"; [ $rc -eq 0 ] || fail "up --curve: $rc $err"
  [ -s "$d/keys/node.key" ] || fail "up --curve wrote no keys"
  run "$vrl" up --env virtual --max-trials 1 --quiet --force --curve --out "$d"
  [ $rc -eq 0 ] || fail "up --force --curve over a --curve run: $rc $err"
  echo mine >"$d/keys/mine.key"
  run "$vrl" up --env virtual --max-trials 1 --quiet --force --out "$d"
  [ $rc -eq 2 ] && grep -q "keys/mine.key.*nothing was removed" <<<"$err" || fail "--force beside a user's key: $rc $err"
  ;;
up_disk_full)
  # the learner cannot write its files, nor its log: vrl up still says why it failed
  d=$tmp/upfull
  run limited 0 "$vrl" up --env virtual --max-trials 2 --quiet --out "$d"
  [ $rc -eq 2 ] || fail "expected exit 2, got $rc: $err"
  grep -q "vrl: error: the learner ended with exit code 2 and .*learner.log holds no reason" <<<"$err" || fail "message: $err"
  [ ! -e "$d/summary.json" ] || fail "a summary.json after failed writes"
  ;;
record_disk_full)
  # --record on a full disk: the error names replay.csv and why; it keeps whole rows (vrl view reads it)
  d=$tmp/rec
  run limited 64 "$vrl" learn --max-trials 3000 --quiet --record --record-every 1 --out "$d"
  [ $rc -eq 2 ] || fail "expected exit 2 when a write fails, got $rc: $err"
  grep -q "vrl: error: writing '$d/replay.csv' failed: File too large; it keeps the complete rows before" <<<"$err" ||
    fail "message: $err"
  [ -z "$(tail -c 1 "$d/replay.csv")" ] || fail "replay.csv ends inside a row: $(tail -c 40 "$d/replay.csv")"
  awk -F, 'NF != 5 { bad = 1; print "bad row " NR ": " $0 } END { exit bad }' "$d/replay.csv" || fail "a broken row"
  [ "$(wc -l <"$d/replay.csv")" -gt 100 ] || fail "no trial recorded before the disk was full"
  # and vrl view takes the folder as it was left (it refused a cut replay.csv)
  "$vrl" view "$d" >"$tmp/view.out" 2>&1 &
  view=$!
  for ((i = 0; i < 300; i++)); do
    grep -q "^view: http" "$tmp/view.out" && break
    kill -0 $view 2>/dev/null || break
    sleep 0.1
  done
  kill -TERM $view 2>/dev/null; wait $view
  grep -q "^view: http" "$tmp/view.out" || fail "vrl view refused the folder: $(cat "$tmp/view.out")"
  ;;
learn_concurrent)
  # two runs into one empty folder at once: the second is refused, naming the first's pid (the
  # first cannot meet its stop rule, which takes a second without the --set, before it is stopped)
  d=$tmp/run
  "$vrl" learn --max-trials 100000 --set run.successes_to_stop=100000 --quiet --out "$d" 2>"$tmp/first.err" >/dev/null &
  first=$!
  wait_for_lock "$d"
  run "$vrl" learn --max-trials 2 --quiet --out "$d"
  [ $rc -eq 2 ] && grep -q "output folder '$d' is in use by another vrl process (pid $first)" <<<"$err" ||
    { kill -TERM $first; wait $first; fail "a second learn beside a running one: $rc $err"; }
  run "$vrl" learn --max-trials 2 --quiet --force --out "$d"
  [ $rc -eq 2 ] && grep -q "pid $first" <<<"$err" || { kill -TERM $first; wait $first; fail "--force: $rc $err"; }
  kill -TERM $first; wait $first; rc=$?
  [ $rc -eq 130 ] || fail "the first run, stopped: exit $rc $(cat "$tmp/first.err")"
  [ ! -e "$d/.vrl-lock" ] || fail "the lock file outlived its run"
  whole_rows "$d/trials.csv"
  # a lock file left by a crashed run is nobody's: the folder counts as its run's alone
  echo 999999 >"$d/.vrl-lock"
  run "$vrl" learn --max-trials 2 --quiet --force --out "$d"; [ $rc -eq 0 ] || fail "after a stale lock: $rc $err"
  e=$tmp/empty; mkdir -p "$e"; echo 999999 >"$e/.vrl-lock"
  run "$vrl" learn --max-trials 2 --quiet --out "$e"; [ $rc -eq 0 ] || fail "a folder with only a stale lock: $rc $err"
  ;;
study_concurrent)
  # a --resume while another study writes the folder is refused too
  d=$tmp/study
  "$vrl" study table1 --seeds 1 --max-trials 100000 --quiet --out "$d" 2>"$tmp/first.err" >/dev/null &
  first=$!
  wait_for_lock "$d"
  run "$vrl" study table1 --seeds 1 --max-trials 1 --quiet --resume --out "$d"
  r1=$rc e1=$err
  run "$vrl" sweep --seeds 1 --max-trials 1 --quiet --resume --out "$d"
  r2=$rc e2=$err
  kill -TERM $first; wait $first
  [ $r1 -eq 2 ] && grep -q "is in use by another vrl process (pid $first)" <<<"$e1" || fail "study --resume: $r1 $e1"
  [ $r2 -eq 2 ] && grep -q "is in use by another vrl process (pid $first)" <<<"$e2" || fail "sweep --resume: $r2 $e2"
  ;;
keygen)
  run "$vrl" keygen robot --dir "$tmp/keys"; [ $rc -eq 0 ] || fail "keygen: $rc $err"
  [ "$(stat -c %a "$tmp/keys/robot.key")" = 600 ] || fail "robot.key mode $(stat -c %a "$tmp/keys/robot.key")"
  before=$(cat "$tmp/keys/robot.key" "$tmp/keys/robot.pub")
  run "$vrl" keygen robot --dir "$tmp/keys"
  [ $rc -eq 2 ] && grep -q "robot.key' exists already" <<<"$err" || fail "a second keygen: $rc $err"
  [ "$(cat "$tmp/keys/robot.key" "$tmp/keys/robot.pub")" = "$before" ] || fail "a key was overwritten"
  run limited 0 "$vrl" keygen arm --dir "$tmp/keys"
  [ $rc -eq 2 ] && grep -q "writing key file '$tmp/keys/arm.key' failed" <<<"$err" || fail "full disk: $rc $err"
  [ ! -e "$tmp/keys/arm.key" ] && [ ! -e "$tmp/keys/arm.pub" ] || fail "keygen left a key behind on a failed write"
  ;;
*) fail "unknown case $case_" ;;
esac
echo "ok: $case_"
