#!/usr/bin/env bash
# The README's test command (`make test`): lint, the core suite without bpy (numpy 2 and 1.26),
# the extension build, then the Blender suite once per bpy release. Creates every venv on first use.
set -uo pipefail
cd "$(dirname "$0")/.."
source tools/matrix.sh
reports=$(mktemp -d)
failed=()

banner() { printf '\n==== %s ====\n' "$*"; }

run_suite() {  # run_suite NAME PYTHON ARGS...: one pytest process, junit report kept for the total
  local name="$1" py="$2"; shift 2
  banner "$name"
  "$py" -m pytest -q -p no:cacheprovider -c tests/pytest.ini --rootdir tests --junitxml="$reports/$name.xml" "$@"
  local rc=$?
  [ $rc -eq 0 ] || failed+=("$name (pytest exit $rc)")
}

banner "environments"
ensure_env "$CORE_ENV" || { echo "Python 3.11 is required"; exit 1; }
ensure_env "$CORE_NP1_ENV" || { echo "Python 3.11 is required"; exit 1; }

banner "lint (ruff)"
.venv/core/bin/ruff check . || failed+=("ruff")

run_suite core .venv/core/bin/python tests/core
run_suite core-numpy1.26 .venv/core-np1/bin/python tests/core

banner "build"
bash tools/build.sh || failed+=("build")

have313=1
tools/find_python.sh 3.13 >/dev/null || have313=0
for env in "${BLENDER_ENVS[@]}"; do
  IFS='|' read -r name version _ <<<"$env"
  if [ "$version" = 3.13 ] && [ $have313 -eq 0 ]; then continue; fi
  if ! ensure_env "$env"; then failed+=("$name (venv)"); continue; fi
  run_suite "$name" ".venv/$name/bin/python" tests/blender
done

banner "summary"
if [ $have313 -eq 0 ]; then
  cat <<'MSG'
!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!
!!  python3.13 NOT FOUND: Blender 5.2 LTS and 5.3 were NOT tested on this machine  !!
!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!
MSG
else
  echo "python3.13: $(tools/find_python.sh 3.13) (Blender 5.2 and 5.3 tested)"
fi
.venv/core/bin/python tools/junit_total.py "$reports"/*.xml
total_rc=$?
rm -rf "$reports"
if [ ${#failed[@]} -gt 0 ] || [ $total_rc -ne 0 ]; then
  printf 'FAILED: %s\n' "${failed[@]}"
  exit 1
fi
