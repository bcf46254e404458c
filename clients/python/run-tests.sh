#!/usr/bin/env bash
# The Python client's tests, from a clean machine: a venv of its own (target/python-venv,
# made by setup-venv.sh), the `ikd` binary (cargo build, with Zenoh for the remote client's
# tests), then pytest against real `ikd serve` processes. Extra arguments go to pytest.
# Environment: PYTHON (interpreter for the venv, default python3), IKD_BIN (a prebuilt ikd
# to test instead of building target/debug/ikd; tests/run-all.sh passes the one its
# `cargo test` built, so the suite builds no second binary), IKD_VENV_READY=1 (setup-venv.sh
# has just run for this source: tests/run-all.sh runs it before `cargo test`).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${CARGO_TARGET_DIR:-$repo/target}/python-venv"

if [ "${IKD_VENV_READY:-}" != 1 ]; then
    "$here/setup-venv.sh"
fi

if [ -z "${IKD_BIN:-}" ]; then
    echo "== cargo build -p ikd-cli --features zenoh"
    (cd "$repo" && cargo build --quiet -p ikd-cli --features zenoh)
    export IKD_BIN="$repo/target/debug/ikd"
elif [ ! -x "$IKD_BIN" ]; then
    echo "run-tests.sh: IKD_BIN=$IKD_BIN is not an executable" >&2
    exit 1
fi

echo "== pytest"
cd "$here"
set +e
# The tests bound every wait themselves; this only stops a run that hangs regardless.
timeout 900 "$venv/bin/python" -m pytest -p no:cacheprovider "$@"
status=$?
set -e
case $status in
    0) ;;
    5) echo "run-tests.sh: no tests were collected" >&2; exit 1 ;;
    124) echo "run-tests.sh: pytest did not finish within 900 s" >&2; exit 1 ;;
    *) exit "$status" ;;
esac
