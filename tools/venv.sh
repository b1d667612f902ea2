#!/usr/bin/env bash
# Create (once) the virtual environment .venv/NAME with interpreter PYTHON and packages.
# Usage: tools/venv.sh NAME PYTHON PACKAGE...
# A stamp holding the package list makes reruns free and re-creates the venv when it changes.
set -euo pipefail
name="$1"; python="$2"; shift 2
dir=".venv/$name"
want="$*"
if [ -f "$dir/.stamp" ] && [ "$(cat "$dir/.stamp")" = "$want" ]; then exit 0; fi
rm -rf "$dir"
echo "creating $dir ($want)" >&2
"$python" -m venv "$dir"
"$dir/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$dir/bin/python" -m pip install --quiet --disable-pip-version-check "$@"
echo "$want" > "$dir/.stamp"
