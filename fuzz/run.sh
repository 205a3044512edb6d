#!/usr/bin/env bash
# Long fuzzing runs of every reader of files from outside (libFuzzer + AddressSanitizer +
# UBSan, clang): builds the preset `fuzz`, writes the seed corpus (the test suite's smoke
# run makes it: valid part files, models, decks, meshes and HDF5 files), then runs each
# target for RUNS inputs (default 100000).
#
#   fuzz/run.sh                 every target
#   RUNS=1000000 fuzz/run.sh msh inp
#
# A crash stops that target and leaves its input in build/fuzz/findings/<target>/: once
# fixed, keep the input in fuzz/regressions/<target>/, where the test suite's smoke run
# reads it on every CI run. The exit code is 1 if any target had a finding.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${RUNS:-100000}"
ALL="part_file model_file inp msh fe_h5 modes_h5 model_h5"
TARGETS="${*:-$ALL}"

cmake --preset fuzz > /dev/null
cmake --build --preset fuzz --target $(for t in $TARGETS; do printf 'fuzz_%s ' "$t"; done)
cmake --preset tests > /dev/null
cmake --build --preset tests --target test_fuzz
rm -rf build/fuzz/seeds
SHIMMY_FUZZ_SEEDS="$PWD/build/fuzz/seeds" build/tests/tests/test_fuzz > /dev/null

# Leaks are not what this looks for (Gmsh and HDF5 keep global state until exit).
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
status=0
for t in $TARGETS; do
  corpus="build/fuzz/corpus/$t"
  findings="build/fuzz/findings/$t"
  mkdir -p "$corpus" "$findings"
  cp -n build/fuzz/seeds/"$t"/* "$corpus"/ 2> /dev/null || true
  [[ -d "fuzz/regressions/$t" ]] && cp -n fuzz/regressions/"$t"/* "$corpus"/ 2> /dev/null || true
  echo "fuzz: $t, $RUNS inputs"
  if build/fuzz/fuzz/"fuzz_$t" -runs="$RUNS" -max_len=1048576 -timeout=30 -rss_limit_mb=4096 \
       -artifact_prefix="$findings/" -print_final_stats=1 "$corpus" > "$findings/log.txt" 2>&1; then
    grep -E "^stat::number_of_executed_units|^Done" "$findings/log.txt" | sed "s/^/fuzz: $t: /" || true
  else
    echo "fuzz: $t: FINDING, see $findings/ (log.txt and the crash input)"
    status=1
  fi
done
exit $status
