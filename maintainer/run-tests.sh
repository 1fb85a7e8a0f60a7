#!/usr/bin/env bash
# Set-up command 2: install, build, and run the whole testsuite (C++ and Python).
set -euo pipefail
cd "$(dirname "$0")/.."
bash maintainer/setup.sh
cd build
ctest --output-on-failure -j "$(nproc)" "$@"
