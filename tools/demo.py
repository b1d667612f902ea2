"""Run ``rotation_points demo`` in bpy with the extension enabled as a user would have it."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "blender"))
import rig  # noqa: E402

home = rig.scratch_home()
ext = rig.enable_extension(home)
try:
    code = ext.blender.cli.main(["demo", *sys.argv[1:]])
finally:
    rig.disable_extension()
sys.exit(code)
