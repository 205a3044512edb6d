#!/usr/bin/env bash
# Installs the dependencies, builds shimmy (release) and runs the pipeline on the shipped
# example nose gear (data/nose_gear). Outputs go to data/nose_gear/out (or $OUT).
#
# Stages present so far: shimmy-mesh and shimmy-reduce (with the eigenfrequency tables). The later stages (reduce, assemble, analyse) are
# appended here as they land, ending with the stability map.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
OUT="${OUT:-out}"
make -C data/nose_gear -j"$(nproc)" OUT="$OUT" all
echo "run-example: outputs in data/nose_gear/$OUT"
ls -l "data/nose_gear/$OUT"
