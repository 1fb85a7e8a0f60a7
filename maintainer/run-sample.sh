#!/usr/bin/env bash
# Set-up command 1: install, build, and run the paper's friction calibration (reference sphere, small defaults).
set -euo pipefail
cd "$(dirname "$0")/.."
bash maintainer/setup.sh
./build/cellflow samples/friction_calibration.py --out out/friction_calibration "$@"
