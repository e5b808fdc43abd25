#!/usr/bin/env bash
# Installs what tools/sumo/plexe_platoon.py needs to run Eclipse SUMO's `CC`
# model (Plexe) for the SUMO conformance traces (tests/data/sumo/): the PyPI
# wheels eclipse-sumo (SUMO's binaries and data, inside the Python package
# `sumo`), libsumo (SUMO in-process, the harness's preferred backend) and
# traci (the socket fallback), pinned to SUMO 1.28.x, the version the traces
# and docs/sumo-cc.md describe. Idempotent: a second run only checks.
# Sets nothing global beyond `pip install`: the harness finds SUMO_HOME from
# the installed `sumo` package (or from SUMO_HOME when that is set).
# Takes about a minute cold (the wheels are ~250 MB), a few seconds warm.
set -euo pipefail

PY="${PYTHON:-python3}"
SUMO_VERSION="1.28.0"
start=$(date +%s)

have_pinned() {
    "$PY" - "$SUMO_VERSION" <<'PY' 2>/dev/null
import sys
from importlib.metadata import version
want = sys.argv[1]
sys.exit(0 if all(version(p) == want for p in ("eclipse-sumo", "libsumo", "traci")) else 1)
PY
}

if ! have_pinned; then
    PIP_ROOT_USER_ACTION=ignore "$PY" -m pip install --quiet --disable-pip-version-check \
        "eclipse-sumo==$SUMO_VERSION" "libsumo==$SUMO_VERSION" "traci==$SUMO_VERSION"
fi

"$PY" - <<'PY'
import os, subprocess
from importlib.metadata import version
given = os.environ.get("SUMO_HOME")  # read first: importing sumo sets it
import sumo
home = given or sumo.SUMO_HOME
binary = os.path.join(home, "bin", "sumo")
banner = subprocess.run([binary, "--version"], capture_output=True, text=True, check=True).stdout.splitlines()[0]
import libsumo, traci  # noqa: F401 - both backends must import
print(f"sumo-setup: eclipse-sumo {version('eclipse-sumo')}, libsumo {version('libsumo')}, traci {version('traci')}")
print(f"sumo-setup: {banner}")
src = "SUMO_HOME as given" if given else "the installed sumo package"
print(f"sumo-setup: the harness takes SUMO_HOME={home} (from {src})")
PY

echo "sumo-setup: done in $(( $(date +%s) - start )) s"
