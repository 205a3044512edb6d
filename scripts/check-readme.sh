#!/usr/bin/env bash
# Runs every command of README.md's ```sh blocks as written, in a scratch folder that sees
# the checkout's data/ (read-only use: the commands write to out/), with the stages in
# BIN_DIR first on PATH. Fails naming the first command that fails.
#
#   scripts/check-readme.sh BIN_DIR
#
# Not run here, and said so: ./scripts/* (run-tests.sh is what CI runs; run-example.sh
# and install-deps.sh install and build; check-layers.sh is a test of its own), cmake
# (configure, build, install: the build this test runs in) and ./fuzz/run.sh (a clang
# build and long runs; the test suite runs its smoke run).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$(realpath "${1:?usage: check-readme.sh BIN_DIR}")"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
ln -s "$root/data" "$work/data"
export PATH="$bin:$PATH"
# One command per line, continuation lines joined, in README order.
mapfile -t commands < <(awk '
  /^```sh/ { inside = 1; next }
  /^```/   { inside = 0; next }
  inside {
    line = $0
    if (pending != "") { line = pending " " line; pending = "" }
    if (line ~ /\\$/) { sub(/\\$/, "", line); pending = line; next }
    print line
  }' "$root/README.md")
ran=0 skipped=0
for c in "${commands[@]}"; do
  trimmed="${c#"${c%%[![:space:]]*}"}"
  [[ -z "$trimmed" || "$trimmed" == \#* ]] && continue
  if [[ "$trimmed" == ./scripts/* || "$trimmed" == cmake* || "$trimmed" == *./fuzz/run.sh* ]]; then
    echo "check-readme: skipped (CI runs it): ${trimmed%%#*}"
    skipped=$((skipped + 1))
    continue
  fi
  echo "check-readme: $trimmed"
  if ! (cd "$work" && bash -c "$trimmed" > "$work/last.log" 2>&1); then
    echo "check-readme: FAILED: $trimmed" >&2
    tail -20 "$work/last.log" >&2
    exit 1
  fi
  ran=$((ran + 1))
done
((ran > 0)) || { echo "check-readme: no command found in README.md" >&2; exit 1; }
echo "check-readme: $ran commands ran as written, $skipped skipped"
