#!/usr/bin/env bash
# Installs python-control 0.10.2 from PyPI (no Slycot: its scipy H-infinity
# norm is what tools/control/string_stability.py uses) when missing, then
# reruns that script against the committed reference
# (tests/data/control/reference.json, which `cargo test` compares with the
# certified norms): the same systems from the built CLI, python-control's
# norms within 1e-6 (relative) of the committed ones (their last digits
# follow the installed scipy), the transfers within 1e-9. About 3 s once
# installed.
# Idempotent. Set CONTROL_INSTALL=0 to skip (not fail) when it is missing.
set -euo pipefail

PY="${PYTHON:-python3}"
start=$(date +%s)
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
if ! "$PY" -c 'import control, importlib.metadata as m; assert m.version("control") == "0.10.2"' 2>/dev/null; then
    if [ "${CONTROL_INSTALL:-1}" = 0 ]; then
        echo "control-setup: python-control 0.10.2 not installed, skipped"
        exit 0
    fi
    PIP_ROOT_USER_ACTION=ignore "$PY" -m pip install --quiet --disable-pip-version-check "control==0.10.2"
fi
if [ -z "${PLATOON_BIN:-}" ]; then
    cargo build --release --quiet --bin platoon
fi
"$PY" tools/control/string_stability.py --check
echo "control-setup: done in $(( $(date +%s) - start )) s"
