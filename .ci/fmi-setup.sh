#!/usr/bin/env bash
# Installs what the FMI interop tests (tests/fmi_*.rs) need: FMPy, to validate
# and simulate the FMUs `platoon fmu` writes, and PythonFMU, to build a
# third-party FMU at test time. Both come from PyPI. Takes a few seconds
# (about 5 s on a warm pip cache, under a minute cold). Also Debian's
# liblapack3 and libblas3, which the authors' LeadCar.so (OpenModelica) links
# (../shared/conformance/pisa-maestro/fmus); installed only when missing.
set -euo pipefail

PY="${PYTHON:-python3}"
start=$(date +%s)

# The authors' FMUs: LeadCar.so needs liblapack.so.3 and libblas.so.3.
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
if ! installed liblapack3 || ! installed libblas3; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    if ! $SUDO apt-get install -y -qq liblapack3 libblas3 >/dev/null 2>&1; then
        $SUDO apt-get update -qq >/dev/null
        $SUDO apt-get install -y -qq liblapack3 libblas3 >/dev/null
    fi
    echo "fmi-setup: installed liblapack3 and libblas3"
fi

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
