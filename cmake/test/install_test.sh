#!/usr/bin/env bash
# An installed vrl on its own (issue 24, item 1): `cmake --install` into a temporary prefix, then,
# in a private mount namespace with the source and build trees hidden under empty folders, what a
# user does from the prefix alone: vrl learn on sim, virtual and real, a one-seed study, a plugin
# built out of tree against the installed CMake package, a program built with pkg-config, and the
# Python module.
#
#   install_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$(realpath "$1")
build=$(realpath "$2")
tmp=$(mktemp -d /tmp/vrl-install-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "FAIL: $*"; exit 1; }

source "$(dirname "$0")/hidden_trees.sh"
need_mount_namespace "$tmp"
cmake --install "$build" --prefix "$prefix" > "$tmp/install.log" || fail "cmake --install: $(tail -5 "$tmp/install.log")"
for f in bin/vrl include/vrl/experiment/learn.h include/vrl/plugin/hardware_plugin.h lib/libvrl_core.a \
         lib/cmake/vrl/vrlConfig.cmake lib/cmake/vrl/vrlConfigVersion.cmake lib/cmake/vrl/vrlTargets.cmake \
         lib/pkgconfig/vrl.pc share/vrl/models/arm.xml share/vrl/models/arm_pole.xml \
         share/vrl/web/public/index.html share/vrl/configs/paper.toml share/vrl/proto/vrl_net.proto; do
  [ -e "$prefix/$f" ] || fail "the install has no $f"
done
site=$(cd "$prefix" && ls -d lib/python3*/dist-packages 2>/dev/null | head -1)
[ -n "$site" ] && [ -e "$prefix/$site/vrl/__init__.py" ] || fail "the install has no Python package under lib/python3*/dist-packages"
# nothing installed names the source or the build tree
if grep -rIl -e "$src" -e "$build" "$prefix" > "$tmp/named.txt"; then
  fail "installed files name the source or build tree: $(head -3 "$tmp/named.txt")"
fi
cp -r "$src/examples/plugin" "$tmp/plugin-src"
cat > "$tmp/pc_program.cpp" <<'CPP'
// a lab's own program, built with pkg-config: two trials of the sim stage
#include <cstdio>
#include <exception>
#include "vrl/core/data_dir.h"
#include "vrl/experiment/learn.h"
int main(int, char** argv) try {
  vrl::experiment::Config c;
  c.run.max_trials = 2;
  auto env = vrl::experiment::make_env(c);
  vrl::experiment::RunOptions o;
  o.out_dir = argv[1];
  const auto s = vrl::experiment::run_learning(c, *env, o);
  std::printf("%d trials, data in %s\n", s.trials, vrl::core::data_dir().c_str());
  return s.trials == 2 ? 0 : 1;
} catch (const std::exception& e) {
  std::printf("error: %s\n", e.what());
  return 2;
}
CPP

cat > "$tmp/inner.sh" <<INNER
set -euo pipefail
fail() { echo "FAIL: \$*"; exit 1; }
cd "$tmp"
v=$prefix/bin/vrl
"\$v" --version
for env in sim virtual real; do
  "\$v" learn --env \$env --max-trials 3 --out runs/\$env --quiet > /dev/null || fail "vrl learn --env \$env"
  [ \$(wc -l < runs/\$env/trials.csv) = 4 ] || fail "vrl learn --env \$env wrote \$(wc -l < runs/\$env/trials.csv) lines"
done
"\$v" study table1 --seeds 1 --max-trials 4 --out study --quiet > study.out || fail "vrl study: \$(cat study.out)"
[ -s study/table1.json ] && [ -s study/index.md ] || fail "the study wrote no table1.json or index.md"
# a plugin built against the installed package alone
cmake -S plugin-src -B plugin-build -G Ninja -DCMAKE_PREFIX_PATH="$prefix" > plugin.log 2>&1 || fail "configuring the plugin: \$(tail -20 plugin.log)"
cmake --build plugin-build >> plugin.log 2>&1 || fail "building the plugin: \$(tail -20 plugin.log)"
"\$v" learn --env real --max-trials 3 --hardware-plugin plugin-build/liblab_plugin.so --out runs/plugin --quiet > /dev/null \
  || fail "vrl learn over the out-of-tree plugin"
cmp -s runs/plugin/trials.csv runs/real/trials.csv || fail "the plugin's run differs from vrl's own"
# a program built with pkg-config
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
g++ -O2 -ffp-contract=off pc_program.cpp -o pc_program \$(pkg-config --cflags --libs vrl) 2> pc.log || fail "building with pkg-config: \$(tail -20 pc.log)"
# a program of its own, outside the prefix, is told where the data is, or says it needs to be
if ./pc_program runs/pc0 > pc0.out 2>&1 || ! grep -q "set VRL_DATA_DIR to it" pc0.out; then
  fail "the pkg-config program without VRL_DATA_DIR: \$(cat pc0.out)"
fi
VRL_DATA_DIR=\$(pkg-config --variable=datadir vrl) ./pc_program runs/pc > pc.out 2>&1 || fail "the pkg-config program: \$(cat pc.out)"
grep -q "2 trials, data in $prefix/lib/pkgconfig/../../share/vrl" pc.out || fail "the pkg-config program: \$(cat pc.out)"
# the Python module
PYTHONPATH="$prefix/$site" /usr/bin/python3 - <<'PY' || fail "the Python module"
import os, vrl, vrl.bridge
env = vrl.make("sim")
obs, info = env.reset(seed=1)
assert obs.shape == (4,), obs
vrl.learn(env="real", max_trials=2, out="runs/python")
m = vrl.Model.load("runs/python/model.vrlm")
import vrl_bridge  # its message module from share/vrl/proto
assert vrl_bridge.pb.Envelope and vrl.bridge.Bridge is vrl_bridge.Bridge
print("python: vrl", getattr(vrl, "__file__", "?"))
PY
echo "installed vrl ran from $prefix alone"
INNER
run_with_trees_hidden "$src" "$build" "$tmp/inner.sh"
