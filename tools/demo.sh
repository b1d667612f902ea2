#!/usr/bin/env bash
# The README's main job (`make demo`): the whole pipeline on the embedded default, in bpy.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/matrix.sh
ensure_env "$DEMO_ENV"
bash tools/wheels.sh
IFS='|' read -r name _ _ <<<"$DEMO_ENV"
exec ".venv/$name/bin/python" tools/demo.py "$@"
