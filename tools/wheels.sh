#!/usr/bin/env bash
# Fetch the bundled trimesh wheel into wheels/ (never committed) unless it is there.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/matrix.sh
if [ ! -f "wheels/$TRIMESH_WHEEL" ]; then
  ensure_env "$CORE_ENV"
  .venv/core/bin/python -m pip download --quiet --disable-pip-version-check --no-deps \
    --only-binary=:all: -d wheels "trimesh==5.2.4"
fi
