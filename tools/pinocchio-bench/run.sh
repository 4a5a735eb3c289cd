#!/usr/bin/env bash
# Run the Pinocchio C++ reference benchmark on a URDF.
#
#   tools/pinocchio-bench/run.sh URDF [--fixed] [--states N] [--rounds R] [--seed S]
#   tools/pinocchio-bench/run.sh talos_full_v2.urdf      # bare names are looked up in
#                                                        # example-robot-data
#   BENCH=bench_prebuilt tools/pinocchio-bench/run.sh ... # use the prebuilt-instantiation binary
#
# Builds first if needed (see build.sh), then prints one JSON object on stdout.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
BUILD="$HERE/build"
BIN_NAME="${BENCH:-bench}"

if [[ $# -lt 1 ]]; then
  echo "usage: $0 URDF [--fixed] [--states N] [--rounds R] [--seed S]" >&2
  exit 2
fi

if [[ "$BIN_NAME" == "bench_prebuilt" ]]; then
  "$HERE/build.sh" --prebuilt >&2
else
  "$HERE/build.sh" >&2
fi

URDF="$1"; shift
if [[ ! -f "$URDF" ]]; then
  ROBOTS="$(cat "$BUILD/robots_dir.txt")"
  FOUND="$(find "$ROBOTS" -name "$(basename "$URDF")" -print -quit 2>/dev/null || true)"
  if [[ -z "$FOUND" ]]; then
    echo "URDF not found: $URDF (also looked under $ROBOTS)" >&2
    exit 1
  fi
  URDF="$FOUND"
fi

# The machine has 2 cores: anything else running (cargo builds...) skews the
# numbers. Sample /proc/stat for 1 s and warn if the CPUs were not idle.
# WAIT_QUIET=SECONDS waits (up to that long) for a quiet machine first.
cpu_busy_pct() {
  local a b
  a=($(head -n1 /proc/stat)); sleep 1; b=($(head -n1 /proc/stat))
  local idle=$(( (b[4] + b[5]) - (a[4] + a[5]) )) total=0 i
  for i in 1 2 3 4 5 6 7 8; do total=$(( total + b[i] - a[i] )); done
  (( total > 0 )) && echo $(( 100 * (total - idle) / total )) || echo 0
}
WAIT_QUIET="${WAIT_QUIET:-0}"
deadline=$(( SECONDS + WAIT_QUIET ))
busy="$(cpu_busy_pct)"
while (( busy > 10 && SECONDS < deadline )); do
  sleep 4; busy="$(cpu_busy_pct)"
done
if (( busy > 10 )); then
  echo "[pinocchio-bench] WARNING: CPUs ${busy}% busy before the run; numbers will be noisy" >&2
fi

exec "$BUILD/$BIN_NAME" "$URDF" "$@"
