#!/usr/bin/env bash
# up_bad_model.sh VRL OUT NOT_A_MODEL: vrl up refuses an arm model MuJoCo cannot load before it starts any
# node or makes the run folder (exit 2, the loader's message), and says nothing is "done".
set -u
vrl=$1 out=$2 bad=$3
rm -rf "$out"
err=$("$vrl" up --env real --max-trials 2 --set "arm.model_path=\"$bad\"" --out "$out" 2>&1 >/dev/null)
rc=$?
[ $rc -eq 2 ] || { echo "expected exit 2, got $rc: $err"; exit 1; }
grep -qF "physics: cannot load model '$bad'" <<<"$err" || { echo "stderr did not name the model: $err"; exit 1; }
[ ! -e "$out" ] || { echo "the run folder $out was made"; exit 1; }
echo "ok: $err"
