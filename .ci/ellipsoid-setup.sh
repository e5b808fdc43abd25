#!/usr/bin/env bash
# Installs the PyPI dependencies of tools/ellipsoid/stealthy_bound.py (numpy,
# scipy, cvxpy 1.9.3 with its bundled solvers; the script uses Clarabel)
# when missing, then runs it: the invariant-ellipsoid (LMI) bound and the
# exact worst case of the linear model of detectors/each-step-radar beside
# platoon's certified numbers (the README's table in "Detectors and stealthy
# attacks"), exit 1 if a check fails. About 10 s once installed. Optional:
# CI does not run it. Idempotent. Set ELLIPSOID_INSTALL=0 to skip (not
# fail) when cvxpy is missing.
set -euo pipefail

PY="${PYTHON:-python3}"
start=$(date +%s)
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
if ! "$PY" -c 'import numpy, scipy, cvxpy, clarabel' 2>/dev/null; then
    if [ "${ELLIPSOID_INSTALL:-1}" = 0 ]; then
        echo "ellipsoid-setup: cvxpy not installed, skipped"
        exit 0
    fi
    PIP_ROOT_USER_ACTION=ignore "$PY" -m pip install --quiet --disable-pip-version-check numpy scipy "cvxpy==1.9.3"
fi
if [ -z "${PLATOON_BIN:-}" ]; then
    cargo build --release --quiet --bin platoon
fi
"$PY" tools/ellipsoid/stealthy_bound.py "$@"
echo "ellipsoid-setup: done in $(( $(date +%s) - start )) s"
