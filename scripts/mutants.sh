#!/usr/bin/env bash
# Mutation testing of the soundness-critical code with cargo-mutants (crates.io).
#
#   bash scripts/mutants.sh                 # every group below
#   bash scripts/mutants.sh attack metrics  # some groups
#   ITERATE=1 bash scripts/mutants.sh ...   # re-test only what a previous run missed
#
# Each group mutates one file (optionally only the functions matching a regex)
# and runs only the tests that target it, so a mutant costs one incremental
# build of one crate plus a few seconds of tests. One job: the machine is small.
# Results: target/mutants/<group>/mutants.out/{caught,missed,unviable,timeout}.txt
# (the README's "Mutation testing" section summarises them). Not part of CI:
# the full run takes about 30 minutes on two cores (reach/src/affine.rs most of it).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo-mutants >/dev/null || cargo install --locked cargo-mutants

# group | file | test package | cargo test args | mutant regex ('' = all)
GROUPS_TABLE='
attack   |model/src/attack.rs    |platoon-model|--lib --test schedule_oracle --test attack_api|
step     |model/src/step.rs      |platoon-sim  |--test conformance --test collision_edge --test integrators --test masters --test metrics_summary|
metrics  |sim/src/metrics.rs     |platoon-sim  |--lib --test collision_edge --test metrics_summary|
interval |reach/src/interval.rs  |platoon-reach|--test interval_oracle|
affine   |reach/src/affine.rs    |platoon-reach|--test affine_oracle|
linear   |reach/src/engine.rs    |platoon-reach|--test linear_bounds|LinearEnclosure::bounds
'

# Mutants share one build directory across groups, so dependencies build once.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/mutants-build}"

run_group() {
  local name=$1 file=$2 pkg=$3 args=$4 re=$5
  # Our own baseline: the selected tests must pass unmutated. (cargo-mutants' baseline
  # builds the mutated package's tests, not --test-package's, so it is skipped.) In its
  # own target dir: artifacts of the mutated copies are newer than this tree's sources,
  # and cargo would take one of them as up to date here.
  # shellcheck disable=SC2086
  if ! CARGO_TARGET_DIR="$PWD/target/mutants-baseline" cargo test --profile mutants -p "$pkg" $args -q >/dev/null 2>&1; then
    echo "== $name: the selected tests fail unmutated: cargo test --profile mutants -p $pkg $args" >&2
    return 1
  fi
  local cmd=(cargo mutants --workspace --file "$file" --test-package "$pkg"
    --jobs 1 --timeout 120 --build-timeout 900 --no-shuffle --baseline skip
    --output "target/mutants/$name")
  [ -n "$re" ] && cmd+=(--re "$re")
  [ -n "${ITERATE:-}" ] && cmd+=(--iterate)
  # As cargo args (not only test args), so that the build, too, is only of these targets.
  for a in $args; do cmd+=(--cargo-arg="$a"); done
  mkdir -p "target/mutants/$name"
  echo "== $name: ${cmd[*]}"
  # cargo-mutants exits non-zero when mutants are missed; the summary says which.
  "${cmd[@]}" || true
  local out="target/mutants/$name/mutants.out"
  for k in caught missed unviable timeout; do
    printf '%s %s %s\n' "$name" "$k" "$( (cat "$out/$k.txt" 2>/dev/null || true) | wc -l)"
  done
}

want=" $* "
while IFS='|' read -r name file pkg args re; do
  name=$(echo "$name" | xargs)
  [ -z "$name" ] && continue
  if [ $# -gt 0 ] && [[ "$want" != *" $name "* ]]; then continue; fi
  run_group "$name" "$(echo "$file" | xargs)" "$(echo "$pkg" | xargs)" "$args" "$(echo "$re" | xargs)"
done <<< "$GROUPS_TABLE"
