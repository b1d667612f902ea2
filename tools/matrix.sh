# The environments of the test matrix, sourced by tools/test.sh and tools/demo.sh.
# name|python version|packages
CORE_ENV="core|3.11|numpy scipy trimesh==5.2.4 dask[distributed] matplotlib pytest hypothesis ruff"
CORE_NP1_ENV="core-np1|3.11|numpy==1.26.4 scipy trimesh==5.2.4 dask[distributed] pytest hypothesis"
BLENDER_ENVS=(
  "bpy-4.2|3.11|bpy==4.2.23 numpy==1.26.4 pytest hypothesis"
  "bpy-4.5|3.11|bpy==4.5.15 numpy>=1.26,<2 pytest hypothesis"
  "bpy-5.0|3.11|bpy==5.0.1 numpy>=1.26,<2 pytest hypothesis"
  "bpy-5.2|3.13|bpy==5.2.4 numpy>=2.2,<3 pytest hypothesis"
  "bpy-5.3|3.13|bpy==5.3.0 numpy>=2.2,<3 pytest hypothesis"
)
DEMO_ENV="${BLENDER_ENVS[1]}"
BENCH_ENV="bench|3.11|numpy scipy trimesh==5.2.4 ezc3d c3d"
TRIMESH_WHEEL="trimesh-5.2.4-py3-none-any.whl"

# ensure_env "name|version|packages": create .venv/name once; prints nothing on success.
# Returns 3 when the interpreter is missing.
ensure_env() {
  local name version pkgs python
  IFS='|' read -r name version pkgs <<<"$1"
  python=$(tools/find_python.sh "$version") || return 3
  # shellcheck disable=SC2086
  tools/venv.sh "$name" "$python" $pkgs
}
