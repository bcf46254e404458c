#!/usr/bin/env bash
# The whole test suite: formatting, lints, every Rust test (unit, property, end-to-end over
# real iceoryx2 between real processes) and the Python client's tests.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
target_dir="${CARGO_TARGET_DIR:-target}"
mkdir -p "$target_dir"
# Clippy checks in a target folder of its own while the tests build: a check build shares no
# artifacts with a build anyway, and on two cores each fills the other's idle moments (a
# build spends much of its time on one long crate at a time).
echo "== cargo clippy, beside the test build (its output follows the build)"
clippy_log="$target_dir/clippy.log"
cargo clippy --workspace --all-targets --target-dir "$target_dir/clippy" -- -D warnings \
    >"$clippy_log" 2>&1 &
clippy=$!
trap 'kill "$clippy" 2>/dev/null || true' EXIT
if [ -x clients/python/run-tests.sh ]; then
    # Before `cargo test`: the benchmark's test measures the Python client from this venv
    # (and under CI may not skip that section).
    echo "== python client venv"
    clients/python/setup-venv.sh
    export IKD_VENV_READY=1
fi
echo "== cargo test --no-run"
cargo test --workspace --all-targets --no-run
echo "== cargo clippy (done beside the build)"
if ! wait "$clippy"; then
    cat "$clippy_log"
    exit 1
fi
tail -n 1 "$clippy_log"
echo "== cargo test"
cargo test --workspace --all-targets
if [ -x clients/python/run-tests.sh ]; then
    echo "== python client tests"
    # The ikd that `cargo test` just built for the CLI's tests. Left to itself, run-tests.sh
    # would `cargo build -p ikd-cli`, whose features unify differently from the workspace
    # test build's, and recompile several crates for a second, equivalent binary.
    ikd_bin="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/debug/ikd"
    if [ -x "$ikd_bin" ]; then
        export IKD_BIN="$ikd_bin"
    fi
    clients/python/run-tests.sh
fi
