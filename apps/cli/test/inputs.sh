#!/usr/bin/env bash
# inputs.sh CASE VRL: input files that are not regular files (a FIFO, a device, a folder) are
# refused at once, saying what they are, with exit 2; nothing waits in open() on a FIFO.
set -u
case_=$1 vrl=$2
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vrl-inputs-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# run CMD... (at most 30 s: a command blocked on a FIFO is a failure), keeping rc and stderr
run() { err=$(timeout 30 "$@" 2>&1 >/dev/null); rc=$?; }
expect2() {
  local regex=$1; shift
  run "$@"
  [ $rc -eq 2 ] || fail "exit $rc (expected 2): $* : $err"
  grep -qE -- "$regex" <<<"$err" || fail "stderr of $* did not match '$regex': $err"
}
mkfifo "$tmp/fifo"
case $case_ in
config)
  expect2 "--config: config file '$tmp/fifo' is a FIFO, not a regular file" "$vrl" learn --config "$tmp/fifo" --out "$tmp/a"
  expect2 "--config: config file '/dev/zero' is a character device, not a regular file" "$vrl" learn --config /dev/zero --out "$tmp/b"
  expect2 "--config: config file '$tmp' is a folder, not a config file" "$vrl" learn --config "$tmp" --out "$tmp/c"
  expect2 "--config: the path is empty" "$vrl" learn --config '' --out "$tmp/d"
  expect2 "--config: config file '/dev/zero' is a character device" "$vrl" study table1 --config /dev/zero --out "$tmp/e"
  expect2 "--config: config file '$tmp/fifo' is a FIFO" "$vrl" sweep --config "$tmp/fifo" --out "$tmp/f"
  expect2 "--sweep: sweep file '$tmp/fifo' is a FIFO" "$vrl" sweep --sweep "$tmp/fifo" --out "$tmp/g"
  expect2 "--config: config file '$tmp/fifo' is a FIFO" "$vrl" config --config "$tmp/fifo"
  expect2 "--plan: plan file '$tmp/fifo' is a FIFO" "$vrl" task --plan "$tmp/fifo" --index 0
  [ ! -e "$tmp/a" ] && [ ! -e "$tmp/b" ] || fail "a refused run made its folder"
  ;;
options)
  expect2 "--hardware-plugin: the path is empty" "$vrl" learn --hardware-plugin '' --out "$tmp/a"
  expect2 "--hardware-plugin: hardware plugin '$tmp' is a folder" "$vrl" learn --hardware-plugin "$tmp" --out "$tmp/b"
  expect2 "--hardware-plugin: hardware plugin '/dev/zero' is a character device" "$vrl" learn --hardware-plugin /dev/zero --out "$tmp/c"
  expect2 "--hardware-plugin: hardware plugin '$tmp/fifo' is a FIFO" "$vrl" learn --hardware-plugin "$tmp/fifo" --out "$tmp/d"
  expect2 "--hardware-plugin: hardware plugin '$tmp/fifo' is a FIFO" "$vrl" study table1 --hardware-plugin "$tmp/fifo" --out "$tmp/e"
  expect2 "--chain: is empty" "$vrl" sweep --chain '' --out "$tmp/f"
  ;;
*) fail "unknown case $case_" ;;
esac
echo "ok: $case_"
