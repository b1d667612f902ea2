"""Blender suite: one bpy per interpreter, the extension enabled once per session."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import rig  # noqa: E402

HOME = rig.scratch_home()

import bpy  # noqa: E402

EXT = rig.enable_extension(HOME)
SHARED = rig.ROOT.parent / "shared" / "data"


def pytest_report_header(config):
    return f"bpy {bpy.app.version_string}, extension module {rig.MODULE}"


def pytest_sessionfinish(session, exitstatus):
    rig.disable_extension()


@pytest.fixture
def ext():
    """The enabled extension package (its core, blender, operators subpackages)."""
    return EXT


@pytest.fixture(autouse=True)
def empty_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context.scene


def shared_folder(name):
    folder = SHARED / name
    if not folder.is_dir():
        pytest.skip(f"{folder} not found (../shared is absent in a fresh clone)")
    return folder


@pytest.fixture
def shared_c3d():
    return shared_folder("c3d")


@pytest.fixture
def shared_mesh():
    return shared_folder("mesh")
