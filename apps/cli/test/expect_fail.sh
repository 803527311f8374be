#!/usr/bin/env bash
# expect_fail.sh REGEX CMD...: passes when CMD exits non-zero and its stderr matches REGEX.
regex=$1; shift
err=$("$@" 2>&1 >/dev/null); rc=$?
if [ $rc -eq 0 ]; then echo "expected failure, got exit 0: $*"; exit 1; fi
if ! grep -qE -- "$regex" <<<"$err"; then echo "stderr did not match '$regex':"; echo "$err"; exit 1; fi
echo "ok (exit $rc): $err"
