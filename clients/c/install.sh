#!/usr/bin/env bash
# Builds the C client (release) and installs it for C and C++ builds:
#   <prefix>/lib/libikd_client.so, libikd_client.a
#   <prefix>/include/ikd_client.h, ikd/client.hpp
#   <prefix>/lib/pkgconfig/ikd_client.pc                       pkg-config ikd_client
#   <prefix>/lib/cmake/ikd_client/ikd_clientConfig.cmake       find_package(ikd_client)
# usage: clients/c/install.sh --prefix DIR [--from DIR]
#   --from DIR  install the libraries already built in DIR (e.g. target/debug) instead of
#               building them (cargo build --release -p ikd-client-c)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
prefix="" from=""
while [ $# -gt 0 ]; do
    case "$1" in
        --prefix) prefix="${2:?--prefix needs a folder}"; shift 2 ;;
        --from) from="${2:?--from needs a folder}"; shift 2 ;;
        *) echo "usage: install.sh --prefix DIR [--from DIR]" >&2; exit 2 ;;
    esac
done
if [ -z "$prefix" ]; then
    echo "usage: install.sh --prefix DIR [--from DIR]" >&2
    exit 2
fi
if [ -z "$from" ]; then
    (cd "$repo" && cargo build --quiet --release -p ikd-client-c)
    from="${CARGO_TARGET_DIR:-$repo/target}/release"
fi
for lib in libikd_client.so libikd_client.a; do
    if [ ! -f "$from/$lib" ]; then
        echo "install.sh: $from/$lib is missing (cargo build -p ikd-client-c)" >&2
        exit 1
    fi
done
mkdir -p "$prefix"
prefix="$(cd "$prefix" && pwd)"
version="$(sed -n 's/^version = "\(.*\)"$/\1/p' "$repo/Cargo.toml" | head -n 1)"

install -d "$prefix/lib/pkgconfig" "$prefix/lib/cmake/ikd_client" "$prefix/include/ikd"
install -m 755 "$from/libikd_client.so" "$prefix/lib/"
install -m 644 "$from/libikd_client.a" "$prefix/lib/"
install -m 644 "$here/include/ikd_client.h" "$prefix/include/"
install -m 644 "$repo/clients/cpp/include/ikd/client.hpp" "$prefix/include/ikd/"
install -m 644 "$here/cmake/ikd_clientConfig.cmake" "$prefix/lib/cmake/ikd_client/"
sed -e "s|@VERSION@|$version|" "$here/cmake/ikd_clientConfigVersion.cmake.in" \
    > "$prefix/lib/cmake/ikd_client/ikd_clientConfigVersion.cmake"
sed -e "s|@PREFIX@|$prefix|" -e "s|@VERSION@|$version|" "$here/cmake/ikd_client.pc.in" \
    > "$prefix/lib/pkgconfig/ikd_client.pc"
echo "installed ikd_client $version into $prefix"
