#!/usr/bin/env bash
# The replay's browser test: writes the replay of scenarios/biped_fall.toml, opens it in
# headless Chromium (check.mjs: t = 0, the landing and the end), and checks that a replay with
# the robot's shapes removed fails the same pixel check (so the check can fail).
#
#   tools/replay-test/run.sh            skips when /usr/bin/chromium is missing
#   SAFFRON_REQUIRE_CHROMIUM=1 tools/replay-test/run.sh    fails instead (CI)
#   tools/replay-test/run.sh --docs     also writes docs/replay-<scenario>.png for every
#                                       shipped scenario (50 ms after the landing)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=out/replay-test
mkdir -p "$out"
saffron=target/release/saffron
cargo build --release -p saffron-cli
if ! command -v node >/dev/null; then
    [ "${SAFFRON_REQUIRE_CHROMIUM:-0}" = 1 ] && { echo "replay browser test failed: node not found"; exit 1; }
    echo "replay browser test skipped: node not found"
    exit 0
fi
(cd tools/replay-test && npm ci --no-audit --no-fund --loglevel=error)
check="node tools/replay-test/check.mjs"

"$saffron" run scenarios/biped_fall.toml --replay "$out/biped_fall.html" --record "$out/biped_fall.json" | tail -2
$check check "$out/biped_fall.html" "$out"
# Without a browser check.mjs has skipped (or failed, in CI): nothing more to check.
[ -x "${CHROMIUM:-/usr/bin/chromium}" ] || exit 0

# Negative control: without the robot's shapes the pixel check must fail.
node -e '
const fs = require("fs");
const r = JSON.parse(fs.readFileSync(process.argv[1], "utf8"));
r.bodies.forEach((b) => { b.shapes = []; });
fs.writeFileSync(process.argv[2], JSON.stringify(r));
' "$out/biped_fall.json" "$out/no_robot.json"
"$saffron" replay "$out/no_robot.json" --out "$out/no_robot.html" >/dev/null
if $check check "$out/no_robot.html" "$out/no_robot" >"$out/no_robot.log" 2>&1; then
    echo "FAIL the pixel check passed a replay without the robot"
    exit 1
fi
grep -q "FAIL t0: .* robot-coloured pixels" "$out/no_robot.log"
echo "ok   a replay without the robot fails the pixel check"

if [ "${1:-}" = --docs ]; then
    for scenario in scenarios/*.toml; do
        name=$(basename "$scenario" .toml)
        "$saffron" run "$scenario" --replay "$out/$name.html" >/dev/null
        $check screenshot "$out/$name.html" "docs/replay-$name.png" after-impact
        ls -l "$out/$name.html" | awk '{print "    replay size " $5 " bytes"}'
    done
fi
