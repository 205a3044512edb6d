#!/usr/bin/env bash
# Installs the dependencies, builds shimmy (release) and runs the pipeline on the shipped
# examples. Outputs go to data/<example>/out (or $OUT).
#
# 1. The castering wheel (data/caster), a small closed-form example: shimmy-assemble,
#    then shimmy-analyse: linear modes, continuation in speed V with its two Hopf points,
#    the Hopf curves in (V, yaw damping) and a time simulation.
# 2. The nose gear (data/nose_gear, its README says what is in it): shimmy-mesh and
#    shimmy-reduce on its flexible parts with the eigenfrequency tables, the airborne modes
#    (the study's Table 7.1), the continuation in V at Fz = 20 kN, and last its stability
#    map in (V, Fz): the Hopf curves, 11 slices in V and 30 time simulations that verify
#    it, in one figure, whose path is the last line printed.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake --preset release
# The four stages only: the benchmarks are not needed for the example.
cmake --build --preset release --target shimmy-mesh shimmy-reduce shimmy-assemble shimmy-analyse
OUT="${OUT:-out}"

BIN=build/release/stages
CASTER="data/caster/$OUT"
mkdir -p "$CASTER"
"$BIN/shimmy-assemble" data/caster/model.toml -o "$CASTER/model.h5"
"$BIN/shimmy-analyse" equilibrium --system "$CASTER/model.h5" -o "$CASTER"
"$BIN/shimmy-analyse" continue --system "$CASTER/model.h5" --set V=1 --parameter V --to 40 -o "$CASTER" --plot
"$BIN/shimmy-analyse" hopf-curve --system "$CASTER/model.h5" --set V=1 --parameter V --to 40 \
  --second c_yaw --second-range 1:60 -o "$CASTER" --plot
"$BIN/shimmy-analyse" simulate --system "$CASTER/model.h5" --set V=10 --t-end 15 -o "$CASTER" --plot
echo "run-example: castering-wheel stability map in $CASTER/hopf-curve_curves.png"

# The four parts of the gear (the rake-15 variant's piston is `make rake15`'s), then its
# analyses, the map first: make starts the map's chain (the parts' mode sets, the model, the
# curves and the 30 simulations) before the airborne table's n_k = 10 mode sets, which fill
# the gaps (67 s against 79 s the other way round).
make -C data/nose_gear -j"$(nproc)" OUT="$OUT" map branch airborne
echo "run-example: nose gear outputs in data/nose_gear/$OUT (airborne_modes.csv, branch/, map/)"
echo "run-example: nose gear stability map in (V, Fz): data/nose_gear/$OUT/map/stability_map.png"
