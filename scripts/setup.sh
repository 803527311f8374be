#!/usr/bin/env bash
# Installs what vrl needs from Debian's packages. Safe to run twice.
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libtomlplusplus-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libmujoco-dev libsleef-dev libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox
  cppzmq-dev libzmq3-dev protobuf-compiler libprotobuf-dev libcpp-httplib-dev
  python3 python3-venv python3-zmq python3-protobuf python3-mypy chromium
  python3-dev pybind11-dev python3-numpy python3-pandas python3-pytest python3-matplotlib
  clang libclang-rt-14-dev
  slurm-wlm munge mkdocs doxygen)
# node for the view's page and browser tests: Debian's, unless a node is already there
command -v node >/dev/null 2>&1 || pkgs+=(nodejs npm)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# the view's front-end libraries and test driver, pinned by web/package-lock.json
web="$(cd "$(dirname "$0")/../web" && pwd)"
if [ ! -d "$web/node_modules/uplot" ] || [ ! -d "$web/node_modules/playwright-core" ] ||
   [ "$web/package-lock.json" -nt "$web/node_modules" ]; then
  (cd "$web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
fi
# Python: a virtual environment over Debian's python3, numpy and pandas (--system-site-packages)
# with the exact versions of python/requirements*.txt from the Python registry. Their wheels are
# kept in .venv/wheels, so that the tests install offline (python/test/pip_test.sh).
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${VRL_VENV:-$root/.venv}"
[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
stamp="$venv/wheels/.downloaded"
if [ ! -f "$stamp" ] || [ "$root/python/requirements.txt" -nt "$stamp" ] ||
   [ "$root/python/requirements-newest.txt" -nt "$stamp" ]; then
  for req in requirements.txt requirements-newest.txt; do
    "$venv/bin/pip" download -q --disable-pip-version-check --only-binary=:all: --no-deps -d "$venv/wheels" \
      -r "$root/python/$req"
  done
  touch "$stamp"
fi
"$venv/bin/pip" install -q --disable-pip-version-check --no-index --find-links "$venv/wheels" \
  -r "$root/python/requirements.txt"
