#!/usr/bin/env bash
# The tree's C++ sources against .clang-format (clang-format 14, Debian's): prints each file
# whose formatting differs, with the command that fixes it, and exits 1.
#
#   scripts/check-format.sh [ROOT]     the checkout at ROOT (default: this one)
set -euo pipefail
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
cd "$root"
if [[ -d .git ]] || git rev-parse --git-dir >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.h' '*.cpp')
else
  mapfile -t files < <(find . -path ./build -prune -o \( -name '*.h' -o -name '*.cpp' \) -print | sed 's|^\./||' | sort)
fi
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if ((${#bad[@]} > 0)); then
  printf 'check-format: not formatted: %s\n' "${bad[@]}"
  echo "check-format: fix with: clang-format -i ${bad[*]}"
  exit 1
fi
echo "check-format: all ${#files[@]} C++ files follow .clang-format"
