#!/usr/bin/env bash
# Saffron's `saffron bench` and Pinocchio's C++ benchmark on the same URDF, back to back in one
# run on this machine, as a table of median ns per call and the ratio Saffron / Pinocchio.
#
#   tools/pinocchio-bench/compare.sh [URDF]   (default: the committed 49-DoF G1 humanoid)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
URDF="${1:-$ROOT/tests/fixtures/robots/humanoid/g1_29dof_with_hand_rev_1_0.urdf}"
OUT="$HERE/build/compare"
mkdir -p "$OUT"
(cd "$ROOT" && cargo build --release -q -p saffron-cli)
"$ROOT/target/release/saffron" bench "$URDF" --root free-flyer --states 2000 --rounds 21 --json > "$OUT/saffron.json"
"$HERE/run.sh" "$URDF" --states 2000 > "$OUT/pinocchio.json"
python3 - "$OUT/saffron.json" "$OUT/pinocchio.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["median_ns"]
p = json.load(open(sys.argv[2]))
pm = p["median_ns"]
print(f"robot {p.get('robot')} nv={p.get('nv')}  Pinocchio {p.get('pinocchio_version')} ({p.get('compiler')})")
print(f"{'algorithm':<14}{'saffron ns':>12}{'pinocchio ns':>14}{'ratio':>8}")
pairs = [("fk","fk"),("crba","crba"),("crba","crba_world"),("rnea","rnea"),("nle","nle"),("aba","aba"),("aba","aba_world"),
         ("jacobians","jacobians"),("com_jacobian","com_jacobian"),("centroidal","centroidal")]
for ours, theirs in pairs:
    if theirs in pm:
        print(f"{ours:<14}{s[ours]:>12.0f}{pm[theirs]:>14.0f}{s[ours]/pm[theirs]:>8.2f}   (vs {theirs})")
if "cholesky" in pm:
    chol = s["crba_cholesky"] - s["crba"]
    print(f"{'cholesky':<14}{chol:>12.0f}{pm['cholesky']:>14.0f}{chol/pm['cholesky']:>8.2f}   (saffron: crba_cholesky - crba)")
PY
