#!/usr/bin/env bash
# Sets up, builds, and runs the main job: the paper's Table 1 study with its defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
exec build/bin/vrl study table1 --out runs/table1 "$@"
