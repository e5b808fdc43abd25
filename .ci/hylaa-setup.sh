#!/usr/bin/env bash
# Installs Hylaa 2.0.2 (the ARCH-COMP tool that runs on this machine) and the
# swiglpk it needs (5.0.10: later swiglpk wheels break Hylaa's LP layer), for
# tools/hylaa/platoon_arch.py, the side-by-side run on the ARCH platoon.
# Idempotent: a second run only checks the versions. Prints the seconds taken.
set -euo pipefail

PY="${PYTHON:-python3}"
start=$(date +%s)
if ! "$PY" -c 'import hylaa, swiglpk, importlib.metadata as m; assert m.version("hylaa") == "2.0.2" and m.version("swiglpk") == "5.0.10"' 2>/dev/null; then
    PIP_ROOT_USER_ACTION=ignore "$PY" -m pip install --quiet --disable-pip-version-check "hylaa==2.0.2" "swiglpk==5.0.10"
fi
"$PY" -c 'import importlib.metadata as m; print("hylaa-setup: hylaa", m.version("hylaa") + ", swiglpk", m.version("swiglpk"))'
echo "hylaa-setup: done in $(( $(date +%s) - start )) s"
