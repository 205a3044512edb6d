#!/usr/bin/env bash
# Installs the dependencies, builds the test preset and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake --preset tests
cmake --build --preset tests
ctest --preset tests
