#!/usr/bin/env bash
# Benchmark of the nose gear end to end (data/nose_gear), in one run on a fresh output
# folder: each stage's time (mesh and reduce of the four parts, assemble, the equilibrium,
# the branch at 20 kN, with dense and with sparse eigenvalues), the stability map (Hopf
# curves in (V, Fz) on the machine's threads,
# and the same curves on one thread as the baseline), the 11 slices in V and the
# simulations that verify it, with the map's cost as a fraction of the simulation grid's
# (the issue's goal: at least 100 times cheaper). The map's times are medians of a few runs.
#
#   bench/nose_gear.sh [BUILD_DIR]     (default build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="$(realpath "${1:-build/release}")/stages"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
M=(make -s -C data/nose_gear -j2 "OUT=$OUT" "SHIMMY_BIN=$BIN")
# Wall times from bash's own clock ($EPOCHREALTIME, microseconds): a `$(date ...)` on each
# side forks and execs two processes inside the interval, about 8 ms, which is 7 % of the
# map's time (and nothing of the simulations').
export LC_ALL=C
declare -A T
step() {  # name, make targets...
  local name=$1; shift
  local t0 t1
  t0=$EPOCHREALTIME
  "${M[@]}" "$@" > "$OUT/$name.log" 2>&1 || { echo "bench: $name failed:"; tail -20 "$OUT/$name.log"; exit 1; }
  t1=$EPOCHREALTIME
  T[$name]=$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')
  printf '%-34s %8.2f s\n' "$name" "${T[$name]}"
}
step "mesh (4 parts, 2 at a time)" "$OUT/cylinder.fe.h5" "$OUT/piston.fe.h5" "$OUT/upper_link.fe.h5" "$OUT/lower_link.fe.h5"
step "reduce (4 parts, n_k = 0)" "$OUT/cylinder.modes.h5" "$OUT/piston.modes.h5" "$OUT/upper_link.modes.h5" "$OUT/lower_link.modes.h5"
step "assemble" "$OUT/model.h5"
step "airborne equilibrium (n_k = 0)" "$OUT/airborne/nk0/equilibrium.h5"
step "branch in V at 20 kN" "$OUT/branch/continue.h5"
step "the same, sparse eigenvalues" "$OUT/sparse/continue_special_points.csv"
step "map: Hopf curves in (V, Fz)" "$OUT/map/hopf-curve.h5"
# The map takes about a tenth of a second, where a busy moment of the machine shows: its time is
# the median of 5 runs (the DAG's own first), each writing afresh.
curves=$(make -s -C data/nose_gear --eval 'print-map-curves: ; @echo $(MAP_CURVES)' print-map-curves)
map_times() {  # threads, runs: the wall time of each run of the map on that many threads
  local k t0 t1
  for ((k = 0; k < $2; ++k)); do
    rm -rf "$OUT/map_again" && mkdir -p "$OUT/map_again"
    t0=$EPOCHREALTIME
    # shellcheck disable=SC2086  # the Makefile's arguments, split as make splits them
    "$BIN/shimmy-analyse" hopf-curve --system "$OUT/model.h5" $curves -j "$1" -o "$OUT/map_again" -q
    t1=$EPOCHREALTIME
    awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }'
  done
}
median() { sort -g | awk '{ t[NR] = $1 } END { print t[int((NR + 1) / 2)] }'; }
map="map: Hopf curves in (V, Fz)"
T[$map]=$({ echo "${T[$map]}"; map_times "$(nproc)" 4; } | median)
printf '%-34s %8.2f s\n' "map: the median of 5 runs" "${T[$map]}"
# The same curves on one thread, in this run: the baseline of the threads' speed-up.
T[one]=$(map_times 1 3 | median)
printf '%-34s %8.2f s (%.2f x the threads; median of 3)\n' "map: the same on one thread" "${T[one]}" \
  "$(awk -v a="${T[one]}" -v b="${T[$map]}" 'BEGIN { print a / b }')"
step "map: 11 slices in V" "$OUT/map/slices.csv"
step "map: 30 simulations (1 s each)" "$OUT/map/simulations.csv"
awk -v m="${T[$map]}" -v s="${T[map: 30 simulations (1 s each)]}" \
  'BEGIN { printf "map (Hopf curves) / simulation grid: %.3g (the simulations cost %.1f maps)\n", m / s, s / m }'
