"""core/ is pure numpy: importing all of it in a fresh interpreter loads no Blender module."""

import subprocess
import sys

from conftest import ROOT

SCRIPT = """
import importlib, pkgutil, sys
sys.path.insert(0, {root!r})
import core
for mod in pkgutil.walk_packages(core.__path__, "core."):
    if mod.name == "core.__main__":
        continue
    importlib.import_module(mod.name)
bad = sorted(m for m in sys.modules if m.split(".")[0] in ("bpy", "mathutils", "bpy_extras"))
print(len([m for m in sys.modules if m.startswith("core.")]), bad)
"""


def test_core_imports_no_blender_module():
    out = subprocess.run([sys.executable, "-c", SCRIPT.format(root=str(ROOT))],
                         capture_output=True, text=True, check=True).stdout.split(maxsplit=1)
    assert int(out[0]) >= 8, "core's modules were not all found"
    assert out[1].strip() == "[]"
