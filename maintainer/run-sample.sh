#!/usr/bin/env bash
# Set-up command 1: install, build, and run the paper's shear-flow cell on small defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
bash maintainer/setup.sh
./build/cellflow samples/shear_flow.py --out out/shear_flow "$@"
