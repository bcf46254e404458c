#!/usr/bin/env bash
# Prints the folder that holds the robot descriptions of the PyPI package example-robot-data
# (the URDF files only), installing them into a cache folder first if they are not there yet:
# ${IKD_CACHE_DIR:-${XDG_CACHE_HOME:-~/.cache}/ikd}/example-robot-data-VERSION. Needs python3
# with pip and access to PyPI the first time (the wheel is ~130 MB; the URDF files 3 MB).
set -euo pipefail
version=6.0.0
cache="${IKD_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/ikd}"
dest="$cache/example-robot-data-$version"
mkdir -p "$cache"
# Tests run in parallel: one installs, the others wait for it.
exec 9>"$cache/.example-robot-data.lock"
flock 9
if [ ! -f "$dest/.complete" ]; then
    work=$(mktemp -d "$cache/.example-robot-data.XXXXXX")
    trap 'rm -rf "$work"' EXIT
    python3 -m pip download --quiet --no-deps --only-binary=:all: \
        --dest "$work" "example-robot-data==$version" >&2
    python3 - "$work" <<'PY'
import pathlib, sys, zipfile
work = pathlib.Path(sys.argv[1])
(wheel,) = work.glob("*.whl")
out = work / "robots"
marker = "/share/example-robot-data/robots/"
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if marker in name and name.endswith(".urdf"):
            target = out / name.split(marker, 1)[1]
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(z.read(name))
PY
    rm -rf "$dest"
    mv "$work/robots" "$dest"
    touch "$dest/.complete"
fi
echo "$dest"
