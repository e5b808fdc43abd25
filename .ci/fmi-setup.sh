#!/usr/bin/env bash
# Installs what the FMI interop tests (tests/fmi_*.rs) need: FMPy, to validate
# and simulate the FMUs `platoon fmu` writes, and PythonFMU, to build a
# third-party FMU at test time. Both come from PyPI. Takes a few seconds
# (about 5 s on a warm pip cache, under a minute cold).
set -euo pipefail

PY="${PYTHON:-python3}"
start=$(date +%s)

PIP_ROOT_USER_ACTION=ignore "$PY" -m pip install --quiet --disable-pip-version-check "fmpy>=0.3.20" "pythonfmu>=0.6.5"

# PythonFMU's Linux binary runs on the libpython of this interpreter, which
# must therefore be a shared library.
"$PY" - <<'PY'
import sysconfig, fmpy, pythonfmu
shared = sysconfig.get_config_var("Py_ENABLE_SHARED")
lib = f"{sysconfig.get_config_var('LIBDIR')}/{sysconfig.get_config_var('INSTSONAME')}"
print(f"fmi-setup: fmpy {fmpy.__version__}, pythonfmu {pythonfmu.__version__}, libpython {lib} (shared: {shared})")
if not shared:
    raise SystemExit("fmi-setup: this Python has no shared libpython; PythonFMU FMUs cannot run (set PYTHON to one that has)")
PY

echo "fmi-setup: done in $(( $(date +%s) - start )) s"
