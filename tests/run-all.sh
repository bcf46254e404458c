#!/usr/bin/env bash
# The whole test suite: formatting, lints, every Rust test (unit, property, end-to-end over
# real iceoryx2 between real processes), the Python client's tests and the C and C++ clients'
# tests.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
if [ -x clients/python/run-tests.sh ]; then
    # Before `cargo test`: the benchmark's test measures the Python client from this venv
    # (and under CI may not skip that section).
    echo "== python client venv"
    clients/python/setup-venv.sh
    export IKD_VENV_READY=1
fi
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
if [ -x clients/cpp/run-tests.sh ]; then
    echo "== C and C++ client tests"
    # The libraries and the ikd that `cargo test` just built (IKD_BIN as above): no second build.
    clients/cpp/run-tests.sh
fi
