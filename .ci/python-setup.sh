#!/usr/bin/env bash
# Installs the Python package and its test dependencies, then runs its tests
# (python/tests: every call against the CLI's answers, the Dask grids on a
# two-process LocalCluster, and docs/examples/platoon-quickstart.ipynb under
# nbclient). `pip install ./python` builds the extension with maturin, which
# pip fetches itself from PyPI (python/pyproject.toml's build-system
# requirement): only Rust and pip are needed. Idempotent: the test
# dependencies are installed only when missing, the package rebuilt
# incrementally (cargo's target dir is shared with the workspace's).
set -euo pipefail

PY="${PYTHON:-python3}"
start=$(date +%s)
cd "$(dirname "$0")/.."
export PIP_ROOT_USER_ACTION=ignore PIP_DISABLE_PIP_VERSION_CHECK=1
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"

# The reference the tests compare with: the CLI binary (PLATOON_BIN, else cargo's).
if [ -z "${PLATOON_BIN:-}" ]; then
    cargo build --release --quiet --bin platoon
fi

if ! "$PY" - <<'PY' 2>/dev/null
import importlib.util, sys
mods = ["pytest", "numpy", "pandas", "dask", "distributed", "nbclient", "nbformat", "ipykernel", "matplotlib", "pyarrow"]
sys.exit(any(importlib.util.find_spec(m) is None for m in mods))
PY
then
    "$PY" -m pip install --quiet pytest numpy pandas "dask[distributed]" nbclient nbformat ipykernel matplotlib pyarrow
    echo "python-setup: installed the test dependencies"
fi

"$PY" -m pip install --quiet ./python
"$PY" -c 'import platoon; print(f"python-setup: platoon {platoon.__version__} from {platoon.__file__}")'
installed=$(( $(date +%s) - start ))

# From the repository root, so `import platoon` is the installed package, not python/platoon/.
"$PY" -m pytest -q -p no:cacheprovider python/tests
echo "python-setup: done in $(( $(date +%s) - start )) s (install ${installed} s)"
