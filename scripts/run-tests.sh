#!/usr/bin/env bash
# Installs the dependencies, builds the test preset and runs the whole test suite; then the
# readers of outside files and the LAPACK wrappers again under AddressSanitizer and UBSan
# (preset asan: the HDF5, TOML and dense-decomposition tests and the fuzz smoke run of every
# reader).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
# Compiler caches keyed on paths relative to the checkout, so that a second clone (CI
# clones afresh) reuses what the first compiled.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
cmake --preset tests
cmake --build --preset tests
ctest --preset tests
cmake --preset asan
cmake --build --preset asan --target test_io test_fuzz
ctest --preset asan -R 'TomlReader|Hdf5|FuzzSmoke|Dense'
