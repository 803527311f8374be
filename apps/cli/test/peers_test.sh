#!/usr/bin/env bash
# peers_test.sh VRL SOURCE_DIR OUT: scripts/peers.sh's quick form writes a Table 1 row for every
# learner and condition, and a second call reuses every finished stage.
set -euo pipefail
vrl=$1 src=$2 out=$3
rm -rf "$out"
quick=(--vrl "$vrl" --out "$out" --seeds 1 --max-trials 30 --set run.success_steps=250)
bash "$src/scripts/peers.sh" "${quick[@]}" >"$out.first.log"
for l in $("$vrl" learn --list-learners); do
  for c in "real only" "simulation, then real" "virtual space, then real"; do
    grep -q "^| $l | $c | " "$out/peers.md" || { echo "peers.md has no row for $l, $c"; cat "$out/peers.md"; exit 1; }
  done
done
/usr/bin/python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
d = json.load(open(os.path.join(out, "peers.json")))
assert set(d) == {"actor_critic", "linear", "lqr"}, sorted(d)
for l, v in d.items():
    assert [c["condition"] for c in v["conditions"]] == ["real_only", "sim_then_real", "virtual_then_real"], l
    for c in v["conditions"]:
        assert len(c["real_trials"]) == 1 and 1 <= c["real_trials"][0] <= 30, (l, c)
PY
cp "$out/peers.md" "$out.first.md"
bash "$src/scripts/peers.sh" "${quick[@]}" >"$out.second.log"
cmp "$out/peers.md" "$out.first.md" || { echo "the second call changed the table"; exit 1; }
/usr/bin/python3 - "$out" <<'PY'
import json, sys, os, glob
for t in glob.glob(os.path.join(sys.argv[1], "*", "table1.json")):
    stages = json.load(open(t))["time"]["stages"]
    assert stages and all(s["resumed"] for s in stages), (t, [s["resumed"] for s in stages])
PY
echo "ok: every learner's Table 1, resumed on the second call"
