#!/bin/bash
# Driver for the AUTO-07p benchmarks; see README.md.
#   run_auto.sh ab B
#   run_auto.sh brusselator N [DSMAX] [--jac 0|1] [--raw-norm] [--keep]
set -u
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY=/usr/bin/python3
[ -x "$PY" ] || PY="$(command -v python3)" || { echo "run_auto: error: python3 not found" >&2; exit 2; }
if [ -z "${AUTO_DIR:-}" ] && [ ! -d /usr/lib/auto-07p/lib ]; then
    echo "run_auto: error: AUTO-07p is not installed (/usr/lib/auto-07p/lib missing; apt-get install auto-07p)" >&2
    exit 2
fi
export OMP_NUM_THREADS=1
exec "$PY" "$HERE/run_auto.py" "$@"
