#!/usr/bin/env bash
# Sets up, builds, and runs the main job: the paper's study with its defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
exec build/bin/vrl learn --env sim --out runs/learn-sim "$@"
