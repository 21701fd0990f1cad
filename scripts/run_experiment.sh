#!/usr/bin/env bash
# The README's main-job command: set up the environment, then run the paper's experiment
# (pre-training near home, both variants, 3 laps of T = 20 s) into runs/latest.
#   scripts/run_experiment.sh [experiment args...]   e.g. --variant tracking --laps 5
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=setup_env.sh
source scripts/setup_env.sh
has_out=0
for arg in "$@"; do
  case "$arg" in --out|--out=*) has_out=1 ;; esac
done
if [ "$has_out" -eq 0 ]; then
  set -- --out runs/latest "$@"
fi
exec python -m dlc_ros.tools.experiment "$@"
