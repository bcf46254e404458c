#!/usr/bin/env bash
# The whole test suite: formatting, lints, every Rust test (unit, property, end-to-end over
# real iceoryx2 between real processes), the Python client's tests and the C and C++ clients'
# tests.
set -euo pipefail
cd "$(dirname "$0")/.."
# Each phase's header with the time it starts, so that a slow suite shows where its time went.
phase() { echo "== [$(date +%T)] $*"; }

# The benchmark's second in-process peer, Orocos KDL (crates/ikd-kdl), from Debian's packages:
# the test build links it into ikd (feature kdl), and its tests run against it.
if ! pkg-config --exists orocos_kdl 2>/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        phase "apt-get install liborocos-kdl-dev (the benchmark's KDL peer)"
        apt-get install -y -q liborocos-kdl-dev >/dev/null \
            || { apt-get update -q >/dev/null && apt-get install -y -q liborocos-kdl-dev >/dev/null; }
    else
        echo "== Orocos KDL not installed and not root: the KDL peer's tests skip (CI fails them)"
    fi
fi
# KDL (above) and Zenoh: the remote transport's tests run over loopback.
features=(--features ikd-cli/kdl,ikd-cli/zenoh)

phase "cargo fmt --check"
cargo fmt --all -- --check
# Lints in the test build itself: clippy-driver as the workspace's compiler wrapper lints
# every workspace crate while compiling it (what `cargo clippy --workspace --all-targets`
# does in a check-only build), so the dependencies are compiled once, not once for clippy
# and once more for the tests. Where clippy-driver is missing, `cargo clippy` runs first.
clippy_driver="$(rustc --print sysroot)/bin/clippy-driver"
if [ -x "$clippy_driver" ]; then
    phase "clippy (-D warnings) in the test build"
    export RUSTC_WORKSPACE_WRAPPER="$clippy_driver"
    export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
else
    phase "cargo clippy"
    cargo clippy --workspace --all-targets "${features[@]}" -- -D warnings
fi
venv_pid=
if [ -x clients/python/run-tests.sh ]; then
    # Before the tests run: the benchmark's test measures the Python client from this venv
    # (and under CI may not skip that section). pip runs beside the build.
    phase "python client venv (in the background, log in target/python-venv.log)"
    mkdir -p "${CARGO_TARGET_DIR:-target}"
    venv_log="${CARGO_TARGET_DIR:-target}/python-venv.log"
    clients/python/setup-venv.sh >"$venv_log" 2>&1 &
    venv_pid=$!
    export IKD_VENV_READY=1
fi
# The whole build in one cargo run, so that both cores stay busy through it: every test
# target (what `cargo test` then runs without compiling anything) and the C client's shared
# and static libraries, which `cargo test` would not build (only a library's rlib) and which
# the bench's C++ rows (bench_quick) and clients/cpp/run-tests.sh link. One run also unifies
# the features: a separate `cargo build -p ikd-client-c` compiled iceoryx2's chain again.
phase "cargo build --all-targets (the test build, linted, and the C client's libraries)"
cargo build --workspace --all-targets "${features[@]}"
if [ -n "$venv_pid" ]; then
    wait "$venv_pid" || { cat "$venv_log"; echo "setup-venv.sh failed" >&2; exit 1; }
    cat "$venv_log"
fi
phase "cargo test"
# --no-fail-fast: one failing test binary does not hide what the others would report.
cargo test --workspace --all-targets --no-fail-fast "${features[@]}"
if [ -x clients/python/run-tests.sh ]; then
    phase "python client tests"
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
    phase "C and C++ client tests"
    # The libraries and the ikd that `cargo test` just built (IKD_BIN as above): no second build.
    clients/cpp/run-tests.sh
fi
phase "done"
