#!/usr/bin/env bash
# Build the installable extension zip into dist/ and validate it with Blender's own validator.
# The trimesh wheel is fetched into wheels/ here (never committed).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/matrix.sh
ensure_env "$CORE_ENV"
ensure_env "${BLENDER_ENVS[0]}"
bash tools/wheels.sh
site=$(echo .venv/bpy-4.2/lib/python3.*/site-packages/bpy/4.*)
ext="$site/scripts/addons_core/bl_pkg/cli/blender_ext.py"
tags="$site/scripts/modules/_bpy_internal/extensions/tags.py"
rm -rf dist && mkdir -p dist
.venv/core/bin/python "$ext" build --source-dir . --output-dir dist --valid-tags "$tags"
zip=$(ls dist/rotation_points-*.zip)
.venv/core/bin/python "$ext" validate --valid-tags "$tags" "$zip"
echo "built $zip"
