#!/usr/bin/env bash
# The large soundness run: the proptests of reach/tests/soundness.rs with many
# more cases than the default test command (1 500 per property). CI runs it
# with PLATOON_SOUNDNESS_CASES=3000 (about 5 minutes on 2 cores); run it with 20000 or more
# before a release, or after touching reach/src or model/src/attack.rs:
#   PLATOON_SOUNDNESS_CASES=20000 bash .ci/soundness-large.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export PLATOON_SOUNDNESS_CASES="${PLATOON_SOUNDNESS_CASES:-3000}"
start=$(date +%s)
cargo test --release -p platoon-reach --test soundness
echo "soundness-large: ${PLATOON_SOUNDNESS_CASES} cases per property in $(( $(date +%s) - start )) s"
