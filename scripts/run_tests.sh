#!/usr/bin/env bash
# The README's test command: set up the environment, then run the test suite.
#   scripts/run_tests.sh [pytest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=setup_env.sh
source scripts/setup_env.sh
exec python -m pytest -ra --timeout=900 "$@"
