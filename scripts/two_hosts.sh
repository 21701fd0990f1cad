#!/usr/bin/env bash
# Two network hosts on one machine (network namespaces + veth), the experiment across the link.
#   sudo scripts/two_hosts.sh [--static-peers] [--keep] experiment --variant tracking --laps 1
#   sudo scripts/two_hosts.sh up|down
# Details: dlc_ros/tools/two_hosts.py (docs/network.md).  The hosts are removed on exit.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=setup_env.sh
source scripts/setup_env.sh
exec python -m dlc_ros.tools.two_hosts "$@"
