#!/usr/bin/env bash
# `pip install .` as a user runs it (issue 24, item 3): into a fresh venv over Debian's python3
# with the newest Gymnasium (python/requirements-newest.txt), offline from the wheels that
# scripts/setup.sh keeps, then, with the source and build trees hidden in a private mount
# namespace, the package from the venv alone: its metadata, the Gymnasium ids and Gymnasium's
# own checker on sim, virtual and real, the vrl program in the venv's bin/, and uninstalling.
#
#   pip_test.sh SOURCE_DIR BUILD_DIR WHEELS_DIR
set -euo pipefail
src=$(realpath "$1")
build=$(realpath "$2")
wheels=$3
tmp=$(mktemp -d /tmp/vrl-pip-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
[ -d "$wheels" ] || { echo "SKIP: no wheels in $wheels (scripts/setup.sh keeps them)"; exit 77; }
source "$(dirname "$0")/../../cmake/test/hidden_trees.sh"
need_mount_namespace "$tmp"
venv=$tmp/venv
/usr/bin/python3 -m venv --system-site-packages "$venv"
pip=("$venv/bin/pip" --disable-pip-version-check --no-input)
"${pip[@]}" install -q --no-index --find-links "$wheels" -r "$src/python/requirements-newest.txt" > "$tmp/req.log" 2>&1 \
  || fail "installing python/requirements-newest.txt: $(tail -5 "$tmp/req.log")"
# pyproject.toml's backend in an isolated build environment, as pip does by default; the build
# folder is kept between runs, and with the build's own compiler and ccache the objects the build
# compiled are reused
settings=(--config-settings="build-dir=$build/pip-build")
cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
[ -n "$cxx" ] && settings+=(--config-settings="cmake.define.CMAKE_CXX_COMPILER=$cxx")
command -v ccache > /dev/null && settings+=(--config-settings=cmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache)
"${pip[@]}" install --no-index --find-links "$wheels" "${settings[@]}" "$src" > "$tmp/pip.log" 2>&1 \
  || fail "pip install .: $(tail -30 "$tmp/pip.log")"

cat > "$tmp/inner.sh" <<INNER
set -euo pipefail
fail() { echo "FAIL: \$*"; exit 1; }
cd "$tmp"
py=$venv/bin/python
"\$py" - <<'PY' || fail "the installed package"
import importlib.metadata as md, os, pickle, sys
import gymnasium, vrl
from gymnasium.utils.env_checker import check_env
assert vrl.__file__.startswith(sys.prefix), (vrl.__file__, sys.prefix)
assert md.version("vrl") == vrl.__version__.split("+")[0], (md.version("vrl"), vrl.__version__)
assert gymnasium.__version__ == "1.4.0", gymnasium.__version__
assert os.path.exists(os.path.join(os.path.dirname(vrl.__file__), "py.typed"))
for gid in ("vrl/Sim-v0", "vrl/Virtual-v0", "vrl/Real-v0"):
    env = gymnasium.make(gid)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=2)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    env.close()
frame = gymnasium.make("vrl/Real-v0", render_mode="rgb_array")
frame.reset(seed=1)
assert frame.render().shape == (400, 600, 3)
pickle.loads(pickle.dumps(frame.unwrapped)).step([0.0])
s = vrl.learn(env="real", seed=1, max_trials=2, out="runs/python")
assert s["trials"] == 2, s
print("python: vrl", vrl.__version__, "from", vrl.__file__, "with gymnasium", gymnasium.__version__)
PY
# without importing vrl first: Gymnasium 1.x imports the module an id names
"\$py" -c 'import gymnasium; e = gymnasium.make("vrl:vrl/Real-v0"); e.reset(seed=1); print("module:id form:", e.spec.id)' \
  || fail "gymnasium.make(\"vrl:vrl/Real-v0\")"
"$venv/bin/vrl" --version
"$venv/bin/vrl" learn --env virtual --max-trials 2 --out runs/cli --quiet > /dev/null || fail "the venv's vrl program"
[ "\$(wc -l < runs/cli/trials.csv)" = 3 ] || fail "the venv's vrl program wrote \$(wc -l < runs/cli/trials.csv) lines"
"$venv/bin/pip" uninstall -q -y vrl || fail "pip uninstall vrl"
left=\$(find "$venv/bin/vrl" "$venv/share/vrl" "$venv/lib/python3"*/site-packages/vrl -type f 2>/dev/null | head -3 || true)
[ -z "\$left" ] || fail "pip uninstall left \$left"
echo "pip-installed vrl ran from its venv alone"
INNER
run_with_trees_hidden "$src" "$build" "$tmp/inner.sh"
