#!/usr/bin/env bash
# Sets up, builds, and runs the main job: the paper's Table 1 study on the calibrated default
# world, 5 seeds (docs/results.md). Arguments go to the study: --seeds N, --resume to continue
# after a crash or Ctrl-C from the stages already finished (or to run it again reusing them),
# or --force to start over. Without either, a study whose folder already holds files refuses
# to run and says so (docs/exit-codes.md, "Run files").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
build/bin/vrl study table1 --out runs/table1 "$@"
