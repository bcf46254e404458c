#!/usr/bin/env bash
# The Python client's venv (python-venv in the cargo target folder: $CARGO_TARGET_DIR or target/): created if missing, then the package with
# its test extras (pytest, numpy, eclipse-zenoh; iceoryx2 from PyPI) installed into it from this
# source.
# run-tests.sh runs this first; tests/run-all.sh runs it before `cargo test`, whose benchmark
# test measures the Python client from this venv, and tells run-tests.sh not to repeat it.
# Environment: PYTHON (interpreter for the venv, default python3).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
venv="${CARGO_TARGET_DIR:-$repo/target}/python-venv"

if [ ! -x "$venv/bin/python" ]; then
    echo "== creating $venv"
    "${PYTHON:-python3}" -m venv "$venv" || {
        echo "setup-venv.sh: cannot create a venv (on Debian/Ubuntu: apt-get install python3-venv)" >&2
        exit 1
    }
fi
echo "== installing ikd-client with its test extras"
# A local directory is rebuilt and reinstalled on every run, so the tests see this source.
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$here[test]"
