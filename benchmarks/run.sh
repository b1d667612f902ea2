#!/usr/bin/env bash
# Benchmarks (figures printed, nothing asserted): C3D reading against ezc3d and the c3d package,
# fits against the MLE and their speed, the truth table (synthetic subjects unlike the figure, with
# soft tissue, fused beside data alone and prior alone; again with the markers placed by eye 30 mm
# further off, as real placements are, and their hinge axes), the real-captures table, segments found
# from the motion (numbered labels, other marker sets), the batch on Dask at 1, 2 and all cores, then Blender import time and Bake Figure
# against the solve on bpy 4.5, and the bake onto users' rigs (Rigify, Mixamo, Unreal).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/matrix.sh
ensure_env "$BENCH_ENV"
ensure_env "$CORE_ENV"
ensure_env "$DEMO_ENV"
.venv/bench/bin/python benchmarks/c3d_read.py "$@"
.venv/bench/bin/python benchmarks/fit_accuracy_speed.py
.venv/bench/bin/python benchmarks/truth.py
.venv/bench/bin/python benchmarks/truth.py --wands 30
.venv/bench/bin/python benchmarks/truth.py --axes 2 --wands 30
.venv/bench/bin/python benchmarks/real_captures.py
.venv/bench/bin/python benchmarks/any_markerset.py
.venv/core/bin/python benchmarks/batch.py
.venv/bpy-4.5/bin/python benchmarks/blender_bench.py "$@"
.venv/bpy-4.5/bin/python benchmarks/retarget.py
.venv/bpy-4.5/bin/python benchmarks/rig_bake.py
