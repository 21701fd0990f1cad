#!/usr/bin/env bash
# The README's main-job command: set up the environment, then run the paper's experiment
# (pre-training near home, both variants, 3 laps of T = 20 s) into a new timestamped
# folder runs/<UTC time>; runs/latest links to it, older runs are kept.
#   scripts/run_experiment.sh [experiment args...]   e.g. --variant tracking --laps 5
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=setup_env.sh
source scripts/setup_env.sh
exec python -m dlc_ros.tools.experiment "$@"
