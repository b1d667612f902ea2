"""What the extension keeps in memory between operators, and who owns it.

The imported captures' samples (so a solve does not read the C3D again) and the scene's current
solve. Both belong to the open Blender file: a ``load_post`` handler drops them when another file
is opened or a new one started. A solve is current while the scene holds the same takes, with
the same import options, from files unchanged on disk; otherwise bake, fit and exports say so.
"""

import os

import bpy

from ..core.errors import CoreError

_CAPTURES = {}   # (source path, file stamp, import options) -> (capture, frames)
_SOLVES = {}     # scene pointer -> (takes identity, Solved)


def stamp(path):
    """'mtime_ns:size' of a file, or '' when it cannot be read: how a changed file is told."""
    try:
        st = os.stat(path)
    except OSError:
        return ""
    return f"{st.st_mtime_ns}:{st.st_size}"


def _capture_key(coll):
    return coll["c3d_source"], coll.get("c3d_stamp", ""), coll["rp_import"]


def keep_capture(coll, capture, frames):
    """Remember an imported take's capture (Blender coordinates) and scene frames (F,)."""
    _CAPTURES[_capture_key(coll)] = (capture, frames)


def capture_of(coll, read):
    """``(capture, frames)`` of a take: from memory, else ``read(coll)`` after checking that the
    file is the one imported.

    Raises
    ------
    CoreError
        The C3D file changed (or went) since it was imported.
    """
    key = _capture_key(coll)
    if key in _CAPTURES:
        return _CAPTURES[key]
    recorded, now = coll.get("c3d_stamp", ""), stamp(coll["c3d_source"])
    if recorded and now != recorded:
        what = "is gone" if not now else "changed on disk"
        raise CoreError(f"{coll['c3d_source']}: the take {coll.name!r} {what} since it was imported; "
                        "import it again")
    _CAPTURES[key] = read(coll)
    return _CAPTURES[key]


def takes_identity(collections):
    """What makes a solve current: each take's name, source, file stamp and import options."""
    return tuple((c.name, c["c3d_source"], c.get("c3d_stamp", ""), c["rp_import"]) for c in collections)


def keep_solve(scene, identity, solved):
    _SOLVES[scene.as_pointer()] = (identity, solved)


def current_solve(scene, identity):
    """The scene's solve if it is current for these takes, else None."""
    entry = _SOLVES.get(scene.as_pointer())
    return entry[1] if entry is not None and entry[0] == identity else None


def forget():
    """Drop every capture and solve (another file was opened)."""
    _CAPTURES.clear()
    _SOLVES.clear()


@bpy.app.handlers.persistent
def _on_load(*_args):
    forget()


def register():
    if _on_load not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.append(_on_load)


def unregister():
    if _on_load in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load)
    forget()

