#!/usr/bin/env bash
# Sets up, builds, and runs the main job: the paper's Table 1 study with its defaults, then the
# same study on near-ideal stand-ins (configs/near-ideal.toml), the comparison that
# docs/results.md rests on. Arguments go to both studies: --seeds 5, --resume to continue
# after a crash or Ctrl-C from the stages already finished (or to run it again reusing them),
# or --force to start over. Without either, a study whose folder already holds files refuses
# to run and says so (README.md, "Exit codes").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
build/bin/vrl study table1 --out runs/table1 "$@"
build/bin/vrl study table1 --config configs/near-ideal.toml --out runs/table1-near-ideal "$@"
