#!/usr/bin/env bash
# Table 2 under four readings of the paper (docs/benchmark.md, "How robust are the conclusions?"):
#   (a) the paper-premise default, (b) drifting odometry, (c) circular hue, (d) the old FCM and
#   Leader settings; then `lostmetric compare` over the four. All runs share one results store,
#   so configurations common to two readings are computed once.
# Usage: scripts/compare_readings.sh OUT_DIR [extra bench options, e.g. --seeds 1 --jobs 2]
set -euo pipefail
out=${1:?usage: scripts/compare_readings.sh OUT_DIR [bench options]}
shift
lm=${LOSTMETRIC:-.venv/bin/lostmetric}
store="$out/results.sqlite"
mkdir -p "$out"
run() { echo "$(date -u +%H:%M:%S) $1"; "$lm" bench --store "$store" --out "$out/$1" \
    --no-progress "${@:2}"; }
run a-default "$@"
run c-circular-hue --signatures red,green,blue,hue-circular,saturation,intensity "$@"
run d-old-modules --params 'fcm={"m": 2.0, "max_iter": 100}' \
    --params 'leader={"threshold": "coverage"}' "$@"
run b-odometry --pose odometry "$@"
"$lm" compare "$out/a-default" "$out/b-odometry" "$out/c-circular-hue" "$out/d-old-modules" \
    --alias hue-circular=hue --out "$out/compare"
