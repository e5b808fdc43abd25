#!/usr/bin/env bash
# Regenerates the SUMO reference traces of tests/data/sumo/ (see its README)
# with tools/sumo/plexe_platoon.py. Needs SUMO 1.28.0 (bash .ci/sumo-setup.sh).
# The output is deterministic: the same SUMO gives byte-identical files.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY="${PYTHON:-python3}"
OUT=tests/data/sumo
PROFILE="0:0,5:1.0,10:0,20:-2.0,24:0,40:0.5,50:0"
LIMITS="0:0,2:3.0,6:0,10:-9.0,14:0,20:-9.0,40:0,45:2.0,55:0"
run() { "$PY" tools/sumo/plexe_platoon.py "$@" | tail -1; }

for c in acc cacc ploeg flatbed; do
    for n in 4 8; do
        run --controller "$c" --cars "$n" --step-length 0.1 --duration 120 \
            --speed 25 --length 4 --profile "$PROFILE" --out "$OUT/${c}_${n}cars_dt0.1.csv"
    done
done
for c in cacc ploeg; do
    run --controller "$c" --cars 4 --step-length 0.01 --duration 60 \
        --speed 25 --length 4 --profile "$PROFILE" --out "$OUT/${c}_4cars_dt0.01.csv"
done
# Limits binding: maxNextSpeed, the engine's [-decel, accel] clamp, max(0, v),
# 0.001 m/s creeping, NUMERICAL_EPS_SPEED, and ACC's CC branch.
for c in acc cacc ploeg flatbed; do
    run --controller "$c" --cars 4 --step-length 0.1 --duration 70 \
        --speed 25 --length 4 --profile "$LIMITS" --out "$OUT/${c}_4cars_dt0.1_limits.csv"
done
