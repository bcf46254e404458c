#!/usr/bin/env bash
# The whole test suite: formatting, lints, every Rust test (unit, property, end-to-end over
# real iceoryx2 between real processes) and the Python client's tests.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --workspace --all-targets
if [ -x clients/python/run-tests.sh ]; then
    echo "== python client tests"
    clients/python/run-tests.sh
fi
