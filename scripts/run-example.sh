#!/usr/bin/env bash
# Installs the dependencies, builds shimmy (release) and runs the pipeline on the shipped
# examples. Outputs go to data/<example>/out (or $OUT).
#
# 1. The nose gear (data/nose_gear): shimmy-mesh and shimmy-reduce on its four flexible
#    parts, with the eigenfrequency tables.
# 2. The castering wheel (data/caster), a small closed-form example: shimmy-assemble,
#    then shimmy-analyse: linear modes, continuation in speed V with its two Hopf points,
#    the Hopf curves in (V, yaw damping) and a time simulation.
# 3. Last, a flexible gear's stability map: the simplified nose gear
#    (data/nose_gear/models/simple_gear.toml: the flexible piston of step 1 on a rigid
#    cylinder, a rigid wheel and the tire) assembled, its Hopf points in V at Fz = 20 kN
#    and their curves in (V, Fz) for Fz from 4 to 24 kN. The full study model with the
#    flexible cylinder, torque links and shock absorber is not there yet.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
OUT="${OUT:-out}"
make -C data/nose_gear -j"$(nproc)" OUT="$OUT" all
echo "run-example: nose gear outputs in data/nose_gear/$OUT"
ls -l "data/nose_gear/$OUT"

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
ls -l "$CASTER"

make -C data/nose_gear -j"$(nproc)" OUT="$OUT" simple-map
echo "run-example: simplified nose gear, stability map in (V, Fz): data/nose_gear/$OUT/simple_map/hopf-curve_curves.png"
