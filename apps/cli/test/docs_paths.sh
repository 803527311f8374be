#!/usr/bin/env bash
# docs_paths.sh SOURCE_DIR: what docs/hardware.md and docs/protocol.md tell a lab about where
# things are holds in this tree (issue 21, item 10): every file of the repository they cite
# exists (the .proto a bridge is generated from, the examples, the tests they name), a plugin
# built through VRL_PLUGIN_DIRS lands where hardware.md says, and VRL_PLUGIN_DIRS is read by the
# build only, as hardware.md says.
set -u
src=$1
cd "$src" || exit 1
bad=0
# repository paths the two documents cite
paths=$(grep -ohE '(src|proto|examples|apps|scripts|docs|fuzz|python|web|bench)/[A-Za-z0-9_./-]*[A-Za-z0-9_]\.(proto|cpp|h|py|sh|md|toml|txt|js|json)' \
  docs/hardware.md docs/protocol.md | sort -u)
[ -n "$paths" ] || { echo "no paths found in the documents"; exit 1; }
for p in $paths; do
  if [ ! -e "$p" ]; then
    echo "cited but missing: $p ($(grep -lF "$p" docs/hardware.md docs/protocol.md | tr '\n' ' '))"
    bad=1
  fi
done
# the .proto a bridge generates its messages from is the one the build compiles
grep -qF 'proto/vrl_net.proto' docs/hardware.md || { echo "hardware.md does not cite proto/vrl_net.proto"; bad=1; }
grep -rqF 'vrl_net.proto' src/vrl/net/CMakeLists.txt || { echo "the build does not compile proto/vrl_net.proto"; bad=1; }
# a folder of VRL_PLUGIN_DIRS is built into build/plugins/<its name>/, and its library stays there
grep -qF 'add_subdirectory("${_dir}" "${PROJECT_BINARY_DIR}/plugins/${_name}")' CMakeLists.txt ||
  { echo "CMakeLists.txt no longer builds VRL_PLUGIN_DIRS into build/plugins/<name>"; bad=1; }
if grep -qE 'CMAKE_LIBRARY_OUTPUT_DIRECTORY' CMakeLists.txt; then
  echo "CMakeLists.txt moves libraries elsewhere: build/plugins/<name>/ in hardware.md is wrong"; bad=1
fi
grep -qF -- '--hardware-plugin build/plugins/vrl-plugin/liblab_plugin.so' docs/hardware.md ||
  { echo "hardware.md's example does not load the plugin from build/plugins/vrl-plugin/"; bad=1; }
# VRL_PLUGIN_DIRS is a build setting: nothing vrl runs reads it
if grep -rnE 'VRL_PLUGIN_DIRS' src apps --include='*.cpp' --include='*.h' | grep -v '^\s*//' | grep -E 'getenv|environ'; then
  echo "vrl reads VRL_PLUGIN_DIRS at run time: hardware.md says it is build-time only"; bad=1
fi
grep -qF 'is a CMake setting read when the build is configured' docs/hardware.md ||
  { echo "hardware.md does not say VRL_PLUGIN_DIRS is build-time only"; bad=1; }
[ $bad -eq 0 ] && echo "ok: $(wc -w <<<"$paths") cited paths exist; the plugin path and VRL_PLUGIN_DIRS hold"
exit $bad
