#!/usr/bin/env bash
# Installs what the test command needs, from PyPI (and Debian's liblapack3 and
# libblas3 for the authors' FMUs): FMPy and PythonFMU for the FMI tests
# (.ci/fmi-setup.sh), SUMO 1.28.0 for the SUMO conformance test
# (.ci/sumo-setup.sh). Idempotent; each script prints what it did and its time.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/fmi-setup.sh
bash .ci/sumo-setup.sh
