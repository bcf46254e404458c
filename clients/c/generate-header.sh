#!/usr/bin/env bash
# Generates include/ikd_client.h from this crate with cbindgen (Debian's `cbindgen` package,
# 0.24: `apt-get install cbindgen`). With --check, compares a fresh generation with the
# committed header instead and fails if they differ (the header must be regenerated and
# committed with every change of the C API).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
header="$here/include/ikd_client.h"
if ! command -v cbindgen >/dev/null; then
    echo "generate-header.sh: cbindgen is missing (apt-get install cbindgen)" >&2
    exit 1
fi
generate() {
    (cd "$here" && cbindgen --quiet --config cbindgen.toml --crate ikd-client-c --output "$1" .)
}
case "${1:-}" in
    --check)
        fresh="$(mktemp)"
        trap 'rm -f "$fresh"' EXIT
        generate "$fresh"
        if ! diff -u "$header" "$fresh"; then
            echo "generate-header.sh: $header is stale: run clients/c/generate-header.sh and commit it" >&2
            exit 1
        fi
        echo "generate-header.sh: $header is up to date"
        ;;
    "") generate "$header" ;;
    *) echo "usage: generate-header.sh [--check]" >&2; exit 2 ;;
esac
