#!/usr/bin/env bash
# The long soak of the property tests and fuzz targets (docs/reliability.md):
# every target with STEWART_SOAK=1 (10^6 cases per Rust target; Python targets
# see crates/stewart-py/tests/test_properties.py), in release, one after the
# other. Takes hours on two cores; run it after scripts/test.sh (which makes
# the virtual environment and installs the wheel). Each target's log and time
# go to target/soak/ (bolero prints the inputs it ran: "rng inputs: N").
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export STEWART_SOAK=1
export PYO3_PYTHON="$root/.venv/bin/python"
mkdir -p target/soak

run() {
    local name="$1"
    shift
    local started=$SECONDS
    printf '==> %s\n' "$name"
    if "$@" >"target/soak/$name.log" 2>&1; then
        printf '    passed in %d s\n' "$((SECONDS - started))"
    else
        printf '    FAILED after %d s: see target/soak/%s.log\n' "$((SECONDS - started))" "$name"
        return 1
    fi
}

# a failing target does not stop the others; the status says whether any failed
status=0
run core-properties cargo test --release -p stewart-core --test properties -- --test-threads 1 || status=1
run sim-properties cargo test --release -p stewart-sim --test properties -- --test-threads 1 || status=1
run readers-fuzz cargo test --release -p stewart-sim --test fuzz -- --test-threads 1 --nocapture || status=1
run cli-fuzz cargo test --release -p stewart-sim --bin stewart fuzz -- --test-threads 1 --nocapture || status=1
if [ "${STEWART_SOAK_PYTHON:-1}" = 1 ]; then
    run python-properties .venv/bin/python -m pytest -q -W error crates/stewart-py/tests/test_properties.py || status=1
fi
exit $status
