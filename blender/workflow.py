"""Solve in the scene: gather the takes, figure, marker set and correlation; run ``core``; show
the data skeleton; keep the result for bake, expansions and exports.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from ..core import solving
from ..core.errors import CoreError
from ..core.files import ASSETS
from ..core.formats import atm
from ..core.formats import correlation as correlation_file
from ..core.formats import markerset as markerset_file
from ..core.maths import rotations, skeleton
from . import anim, state
from .figure import figure_armature, figure_from_armature
from .markers import scene_capture, takes
from .oprun import Loaded

SKELETON_TAG = "rotation_points_data_skeleton"
SPHERE_SIGMAS = 3.0      # a joint sphere's radius in standard errors
MIN_SPHERE = 0.005       # metres: a sphere stays visible however small the error
AXIS_LENGTH = 0.12       # metres: hinge axis arrows


@dataclass(eq=False)
class Solved:
    """What a solve leaves for later operators."""

    solution: object
    figure: object
    markerset: object
    takes: list            # take collection names, in solution order
    frames: list           # (F,) scene frames per take
    captures: list


def inputs(context, figure="", markerset="", markerset_dir="", correlation=""):
    """(figure, marker set or None, correlation or None) for a solve.

    figure: an ATM file used when the scene holds no imported figure (default: human16);
    markerset: a marker-set file (default: detected from the labels); correlation: a
    correlation file, whose MARKERSET is looked up in ``markerset_dir`` (default: the bundled
    sets). Paths may be Blender-relative (``//``).
    """
    arm = figure_armature(context.scene)
    if arm is not None:
        fig, _ = figure_from_armature(arm)
    else:
        fig = atm.read(bpy.path.abspath(figure) if figure else ASSETS / "human16.atm")
    corr = correlation_file.read(bpy.path.abspath(correlation)) if correlation else None
    path = markerset_path(markerset, markerset_dir, corr)
    ms = markerset_file.read(path) if path is not None else None
    if ms is not None:
        markerset_file.check_against(ms, fig)
    return fig, ms, corr


def markerset_path(markerset="", markerset_dir="", corr=None):
    """The marker set: the correlation's MARKERSET (inside ``markerset_dir``, default the
    bundled sets), the file ``markerset``, or None: the bundled set that names most labels."""
    if corr is not None:
        return correlation_file.markerset_path(corr, markerset_folder(markerset_dir))
    return Path(bpy.path.abspath(markerset)) if markerset else None


def markerset_folder(markerset_dir):
    """The marker-set folder of a (Blender-relative) directory setting; the bundled sets when
    it is empty (:func:`core.formats.correlation.markerset_folder`)."""
    return correlation_file.markerset_folder(bpy.path.abspath(markerset_dir) if markerset_dir else "")


def markerset_names(settings, edit_text=""):
    """The marker-set files (names) in the panel's folder that contain ``edit_text``: the Marker
    Set field's suggestions."""
    folder = markerset_folder(settings.markerset_dir)
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.glob("*.txt") if edit_text.lower() in p.name.lower())


def panel_markerset(settings):
    """The marker-set file the panel's folder and file settings name, or ''."""
    if not settings.markerset_file:
        return ""
    return str(markerset_folder(settings.markerset_dir) / settings.markerset_file)


@dataclass(eq=False)
class SolveInputs:
    """What a solve reads from the scene before ``core`` runs (:func:`solve_inputs`): nothing in it
    is a Blender object, so the solve itself may run on another thread."""

    takes: list            # take collection names
    identity: object       # the takes as :func:`state.takes_identity` saw them
    captures: list
    frames: list
    figure: object
    markerset: object
    correlation: object


def solve_inputs(context, figure="", markerset="", markerset_dir="", correlation=""):
    """The scene's takes and the solve's :func:`inputs`, read once (a :class:`SolveInputs`)."""
    colls = takes(context.scene)
    if not colls:
        raise CoreError("no capture in the scene: import a C3D file first")
    fig, ms, corr = inputs(context, figure, markerset, markerset_dir, correlation)
    captures, frames = zip(*(scene_capture(c) for c in colls))
    return SolveInputs([c.name for c in colls], state.takes_identity(colls), list(captures), list(frames), fig, ms,
                       corr)


def compute(prepared, progress=None):
    """``core``'s solve of prepared inputs (no Blender data touched)."""
    return skeleton.solve(prepared.captures, prepared.figure, prepared.markerset, prepared.correlation,
                          progress=progress)


def store(context, prepared, solution):
    """Show and keep a solve of :func:`solve_inputs`' takes; returns ``Loaded(Solved, warnings)``.

    Raises
    ------
    CoreError
        Nothing could be solved, or the scene's takes changed since they were read.
    """
    scene = context.scene
    colls = takes(scene)
    if state.takes_identity(colls) != prepared.identity:
        raise CoreError("the scene's takes changed while they were being solved: nothing was stored; "
                        "press Solve again")
    why = solving.unsolved(solution)
    if why is not None:
        raise CoreError(why)
    ms = prepared.markerset if prepared.markerset is not None else solution.used_markerset
    solved = Solved(solution, prepared.figure, ms, list(prepared.takes), list(prepared.frames),
                    list(prepared.captures))
    build_data_skeleton(context, solved)
    _store_results(scene, solution)       # last: nothing after it can fail and leave it half-done
    state.keep_solve(scene, prepared.identity, solved)
    return Loaded(solved, list(solution.warnings))


def solve(context, progress=None, figure="", markerset="", markerset_dir="", correlation=""):
    """Solve every imported take of the scene (they pool as one actor) with :func:`inputs`;
    returns ``Loaded(Solved, warnings)``."""
    prepared = solve_inputs(context, figure, markerset, markerset_dir, correlation)
    return store(context, prepared, compute(prepared, progress))


def last(context):
    """The scene's current solve.

    Raises
    ------
    CoreError
        No capture in the scene, or no solve of the takes the scene holds now (none yet, the
        takes or their import options changed, or the file was opened since).
    """
    colls = takes(context.scene)
    if not colls:
        raise CoreError("no capture in the scene: import a C3D file first")
    solved = state.current_solve(context.scene, state.takes_identity(colls))
    if solved is None:
        raise CoreError("no current solve of the scene's takes: press Solve (none yet, the takes changed, "
                        "or the file was opened since the last one)")
    return solved


def found_part(scene):
    """The part of the person the scene's last solve laid from the motion ('' the whole person, or
    none found; :func:`core.maths.discovery.discover`)."""
    found = json.loads(scene.get("rotation_points_solution", "{}")).get("found") or {}
    return found.get("part", "")


def _store_results(scene, solution):
    items = scene.rotation_points.joints
    items.clear()
    for j in solution.joints:
        item = items.add()
        item.name, item.segment, item.kind, item.solved = j.name, j.segment, j.kind, j.solved
        item.center = np.nan_to_num(j.center_in_parent).tolist()
        item.axis = np.nan_to_num(j.axis_in_parent).tolist()
        item.rms, item.std_error, item.samples = float(np.nan_to_num(j.rms)), float(
            np.nan_to_num(j.std_error)), int(j.n)
        item.data_share = float(np.nan_to_num(j.data_share))
        item.method, item.prior_source = j.method, j.prior_source
        item.implausible = bool(j.implausible)
        item.warnings = "; ".join(j.warnings)
    scene["rotation_points_solution"] = json.dumps(solution.as_dict(), allow_nan=False)
    if solution.found is not None:
        from ..core.maths import discovery
        scene["rotation_points_found"] = "\n".join([solution.matched] + discovery.lines(solution.found))
    elif "rotation_points_found" in scene:
        del scene["rotation_points_found"]


def _remove_data_skeleton(scene):
    for coll in [c for c in bpy.data.collections if c.get(SKELETON_TAG)]:
        for ob in list(coll.objects):
            bpy.data.objects.remove(ob, do_unlink=True)
        bpy.data.collections.remove(coll)


def animate_object(ob, action_name, frames, location=None, quaternion=None):
    """Bulk location (F, 3) / quaternion (F, 4) keys at scene frames (F,); NaN frames are gaps."""
    fcurves = anim.fcurves_for(ob, action_name)
    if location is not None:
        ok = np.isfinite(location).all(axis=1)
        for i in range(3):
            anim.write_keys(fcurves, "location", i, frames[ok], location[ok, i])
        if ok.any():
            ob.location = location[np.flatnonzero(ok)[0]]
    if quaternion is not None:
        ob.rotation_mode = 'QUATERNION'
        ok = np.isfinite(quaternion).all(axis=1)
        for i in range(4):
            anim.write_keys(fcurves, "rotation_quaternion", i, frames[ok], quaternion[ok, i])
    return fcurves


def build_data_skeleton(context, solved):
    """One empty per joint centre (a sphere of radius 3 standard errors) and an arrow per hinge axis,
    animated with the first take."""
    scene = context.scene
    _remove_data_skeleton(scene)
    coll = bpy.data.collections.new("Data Skeleton")
    coll[SKELETON_TAG] = True
    scene.collection.children.link(coll)
    sol, frames = solved.solution, solved.frames[0]
    take = sol.takes[0]
    show_spheres = scene.rotation_points.show_joint_spheres
    show_axes = scene.rotation_points.show_joint_axes
    for k, j in enumerate(sol.joints):
        if not j.solved:
            continue
        ob = bpy.data.objects.new(f"Joint {j.name}", None)
        ob.empty_display_type = 'SPHERE'
        ob.empty_display_size = max(SPHERE_SIGMAS * np.nan_to_num(j.std_error), MIN_SPHERE)
        ob["rp_joint"], ob["rp_kind"] = j.name, j.kind
        ob.hide_viewport = not show_spheres
        coll.objects.link(ob)
        animate_object(ob, f"{solved.takes[0]}|{ob.name}", frames, location=take.centres[:, k])
        if j.kind == "hinge":
            seg = solved.figure.segment(j.segment)
            axis = np.einsum("fij,j->fi", take.axes[:, seg.parent], j.axis_in_parent)
            arrow = bpy.data.objects.new(f"Axis {j.name}", None)
            arrow.empty_display_type = 'SINGLE_ARROW'
            arrow.empty_display_size = AXIS_LENGTH
            arrow["rp_joint"] = j.name
            arrow.hide_viewport = not show_axes
            coll.objects.link(arrow)
            q = np.full((len(axis), 4), np.nan)
            ok = np.isfinite(axis).all(axis=1)
            q[ok] = rotations.quaternions_turning_z_to(axis[ok])
            animate_object(arrow, f"{solved.takes[0]}|{arrow.name}", frames, location=take.centres[:, k],
                           quaternion=q)
    return coll
