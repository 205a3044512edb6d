#!/usr/bin/env bash
# The stage libraries' layering, checked over the include graph: each folder includes only
# from the folders below it (DESIGN.md: io <- mesh <- reduce <- assemble; the continuation
# engine, analyse/, on io alone, so that it knows nothing of landing gears; the stage
# mains, tests and benchmarks on anything). Prints each violation as file:line and exits 1.
#
#   scripts/check-layers.sh [ROOT]     the tree at ROOT (default: this checkout)
#   scripts/check-layers.sh --self-test   also shows that a violation is caught
set -euo pipefail

declare -A allowed=(
  [io]="io"
  [mesh]="io mesh"
  [reduce]="io mesh reduce"
  [assemble]="io mesh reduce assemble"
  [analyse]="io analyse"
  [fuzz]="io mesh reduce assemble fuzz"
)
layers="io mesh reduce assemble analyse stages fuzz"

check() {
  local root="$1" bad=0
  for folder in "${!allowed[@]}"; do
    [[ -d "$root/$folder" ]] || continue
    while IFS=: read -r file line text; do
      target=$(sed -E 's/.*#include "([a-z_]+)\/.*/\1/' <<< "$text")
      [[ " $layers " == *" $target "* ]] || continue  # not a stage library (tests/support, ...)
      if [[ " ${allowed[$folder]} " != *" $target "* ]]; then
        echo "${file#"$root"/}:$line: $folder/ includes $target/ (allowed: ${allowed[$folder]})"
        bad=1
      fi
    done < <(grep -rnE '^#include "[a-z_]+/' "$root/$folder" --include='*.h' --include='*.cpp' || true)
  done
  return $bad
}

if [[ "${1:-}" == "--self-test" ]]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  mkdir -p "$tmp/analyse" "$tmp/assemble"
  printf '#include "analyse/system.h"\n#include "io/error.h"\n' > "$tmp/analyse/good.cpp"
  printf '#include "analyse/system.h"\n#include "assemble/model.h"\n' > "$tmp/analyse/bad.cpp"
  if out=$(check "$tmp"); then
    echo "check-layers: self-test: a violation went unnoticed"
    exit 1
  fi
  [[ "$out" == "analyse/bad.cpp:2: analyse/ includes assemble/"* ]] || { echo "check-layers: self-test: $out"; exit 1; }
  echo "check-layers: self-test: the violation is reported as $out"
  shift
fi
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
if check "$root"; then
  echo "check-layers: every include points down the stack"
else
  exit 1
fi
