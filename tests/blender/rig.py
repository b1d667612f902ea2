"""Start bpy in a scratch home and enable the extension as a user would (BLENDER.md).

Imported by conftest.py before anything else touches bpy; also used by tools/demo.py.
"""

import importlib
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets"       # the bundled figure and marker sets (core.files.ASSETS in the extension)
EXT_ID = "rotation_points"
REPO_MODULE = "tests_repo"
MODULE = f"bl_ext.{REPO_MODULE}.{EXT_ID}"


def scratch_home():
    """Point every directory bpy writes to at a fresh temporary folder (before importing bpy)."""
    if "bpy" in sys.modules:
        raise RuntimeError("scratch_home() must run before bpy is imported")
    home = Path(tempfile.mkdtemp(prefix="rotation_points_home_"))
    for var in ("HOME", "XDG_CACHE_HOME", "XDG_CONFIG_HOME", "MESA_SHADER_CACHE_DIR"):
        os.environ[var] = str(home)
    os.environ["BLENDER_USER_RESOURCES"] = str(home / "blender")
    return home


def enable_extension(home):
    """Register a scratch extension repository holding a link to the work tree; enable it.

    Returns the imported extension module.
    """
    bpy = importlib.import_module("bpy")   # first: it puts addon_utils on the path
    import addon_utils

    repo_dir = home / "extensions_repo"
    repo_dir.mkdir(exist_ok=True)
    link = repo_dir / EXT_ID
    if not link.exists():
        link.symlink_to(ROOT, target_is_directory=True)
    bpy.context.preferences.extensions.repos.new(
        name="tests", module=REPO_MODULE, custom_directory=str(repo_dir), source='USER')
    errors = []
    addon_utils.enable(MODULE, default_set=True, handle_error=errors.append)
    if errors or MODULE not in sys.modules:
        raise RuntimeError(f"enabling {MODULE} failed: {errors}")
    return sys.modules[MODULE]


def disable_extension():
    importlib.import_module("bpy")
    import addon_utils
    addon_utils.disable(MODULE, default_set=True)
