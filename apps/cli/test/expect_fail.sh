#!/usr/bin/env bash
# expect_fail.sh [--rc N] REGEX CMD...: passes when CMD exits non-zero (with --rc, exactly N) and
# its stderr matches REGEX.
want=""
if [ "$1" = "--rc" ]; then want=$2; shift 2; fi
regex=$1; shift
err=$("$@" 2>&1 >/dev/null); rc=$?
if [ $rc -eq 0 ]; then echo "expected failure, got exit 0: $*"; exit 1; fi
if [ -n "$want" ] && [ "$rc" -ne "$want" ]; then echo "expected exit $want, got $rc: $*"; echo "$err"; exit 1; fi
if ! grep -qE -- "$regex" <<<"$err"; then echo "stderr did not match '$regex':"; echo "$err"; exit 1; fi
echo "ok (exit $rc): $err"
