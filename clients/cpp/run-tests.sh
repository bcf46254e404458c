#!/usr/bin/env bash
# The C and C++ clients' tests, as a user's project sees the library: checks that the
# committed header is what cbindgen generates, installs libikd_client (clients/c/install.sh)
# into a temporary prefix, builds clients/cpp/tests with CMake against it (find_package),
# checks the pkg-config file, and runs the C test (shared and static library) and the C++
# test against real `ikd serve` processes in a private iceoryx2 namespace.
# Environment: IKD_BIN (a prebuilt ikd, default target/debug/ikd, built if missing);
# CARGO_TARGET_DIR. The libraries of target/debug are reused when they are newer than the
# sources (tests/run-all.sh's `cargo test` has just built them), else built.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
target="$(mkdir -p "${CARGO_TARGET_DIR:-$repo/target}" && cd "${CARGO_TARGET_DIR:-$repo/target}" && pwd)"

missing=()
command -v cmake >/dev/null || missing+=(cmake)
command -v cbindgen >/dev/null || missing+=(cbindgen)
command -v pkg-config >/dev/null || missing+=(pkg-config)
if [ ${#missing[@]} -gt 0 ]; then
    echo "== apt-get install ${missing[*]} (missing)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi

echo "== header check"
"$repo/clients/c/generate-header.sh" --check

libs="$target/debug"
stale=""
for lib in libikd_client.so libikd_client.a; do
    # (Test-only sources do not go into the library.)
    if [ ! -f "$libs/$lib" ] || [ -n "$(find "$repo/clients/c/src" "$repo/clients/c/build.rs" \
        "$repo/clients/rust/src" "$repo/crates/ikd-wire/src" -name '*.rs' ! -name tests.rs \
        -newer "$libs/$lib" -print -quit)" ]; then
        stale=1
    fi
done
if [ -n "$stale" ]; then
    echo "== cargo build -p ikd-client-c"
    (cd "$repo" && cargo build --quiet -p ikd-client-c)
fi
if [ -z "${IKD_BIN:-}" ]; then
    IKD_BIN="$target/debug/ikd"
    if [ ! -x "$IKD_BIN" ]; then
        echo "== cargo build -p ikd-cli"
        (cd "$repo" && cargo build --quiet -p ikd-cli)
    fi
fi
export IKD_BIN

work="$(mktemp -d "${TMPDIR:-/tmp}/ikd-cpp-tests.XXXXXX")"
# The namespace on tmpfs where there is one (iceoryx2 fsyncs a file per service and port).
shm=/dev/shm
[ -d "$shm" ] && [ -w "$shm" ] || shm="$work"
label="ikdcpp$$"
server=""
cleanup() {
    if [ -n "$server" ]; then kill -9 "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true; fi
    rm -rf "$work" "$shm/$label"-*
    rm -f "$shm/${label}"x* 2>/dev/null || true
}
trap cleanup EXIT

echo "== install into a temporary prefix"
"$repo/clients/c/install.sh" --prefix "$work/prefix" --from "$libs"

# Configures and builds the CMake project $1 into $work/$2 against the installed prefix.
build_project() {
    cmake -S "$1" -B "$work/$2" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Debug \
        >"$work/$2.log" 2>&1 || { cat "$work/$2.log"; exit 1; }
    cmake --build "$work/$2" --parallel 2 >>"$work/$2.log" 2>&1 || { cat "$work/$2.log"; exit 1; }
}
echo "== cmake: configure and build clients/cpp/tests and clients/cpp/examples"
build_project "$here/tests" build
build_project "$here/examples" examples

echo "== pkg-config"
flags="$(PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig" pkg-config --cflags --libs ikd_client)"
# shellcheck disable=SC2086 # the flags are words
cc -std=c11 -Wall -Werror -o "$work/pkg-config-check" -x c - $flags <<'C'
#include <ikd_client.h>
int main(void) { ikd_options o; ikd_options_default(&o); return o.timeout_us > 0 ? 0 : 1; }
C
LD_LIBRARY_PATH="$work/prefix/lib" "$work/pkg-config-check"

# A namespace of its own for each test: a unique prefix and root folder, as the Rust and
# Python tests make theirs (short: iceoryx2's socket paths under the root must fit 108 bytes).
n=0
namespace() {
    n=$((n + 1))
    ns="$shm/$label-$n"
    mkdir -p "$ns"
    printf '[global]\nroot-path = "%s/"\nprefix = "%sx%s_"\n' "$ns" "$label" "$n" >"$ns/iceoryx2.toml"
}

status=0
for test in c_client_test c_client_test_static cpp_client_test; do
        namespace
    echo "== $test"
    # The tests bound every wait themselves; this only stops a run that hangs regardless.
    if ! (cd "$repo" && IKD_TEST_CONFIG="$ns/iceoryx2.toml" IKD_TEST_DIR="$ns" \
        timeout 120 "$work/build/$test"); then
        status=1
        echo "---- serve.log of $test"
        tail -n 40 "$ns/serve.log" 2>/dev/null || true
    fi
done
echo "== examples: teleop (unpaced) and latency (300 steps at 1 kHz)"
namespace
(cd "$repo" && exec "$IKD_BIN" serve --iceoryx-config "$ns/iceoryx2.toml" --summary-secs 3600 \
    --instance tr400=tr400 >"$ns/serve.log" 2>&1) &
server=$!
examples=1
timeout 60 "$work/examples/teleop" --config "$ns/iceoryx2.toml" --fast | tail -n 4 || examples=0
timeout 60 "$work/examples/latency" --config "$ns/iceoryx2.toml" --steps 300 --warmup 50 || examples=0
if [ "$examples" = 1 ]; then
    echo "examples: 2 passed, 0 failed"
else
    echo "examples: failed"
    status=1
fi
exit "$status"
