"""The panel's drawing options: data paths, figures, floor, joint spheres and axes."""

import bpy

from ..core.errors import CoreError
from ..core.formats import markerset
from .figure import figure_armatures
from .markers import takes

FLOOR_TAG = "rotation_points_floor"
CORRELATED = (0.75, 0.9, 1.0)     # lighter paths for markers the marker set knows
UNCORRELATED = (0.25, 0.3, 0.4)
FLOOR_SIZE = 10.0                 # metres


def _markers(scene):
    """The imported markers (not the model outputs a lab pipeline stores as points)."""
    return [o for c in takes(scene) for o in c.objects if "c3d_label" in o and o.get("c3d_kind", "marker") == "marker"]


def _known_labels(scene):
    """Normalised labels of the chosen marker set, or of every bundled set when none is chosen."""
    from .workflow import panel_markerset
    try:
        path = panel_markerset(scene.rotation_points)
        sets = [markerset.read(path)] if path else markerset.bundled()
    except CoreError:
        return set()
    return {markerset.normalise(m.label) for ms in sets for m in ms.markers}


def data_paths(context, show):
    """Motion paths over the scene range; colour says whether the marker set knows the marker."""
    scene = context.scene
    obs = _markers(scene)
    known = _known_labels(scene) if show else set()
    for ob in obs:
        viz = ob.animation_visualization.motion_path
        viz.type = 'RANGE'
        viz.frame_start, viz.frame_end = scene.frame_start, scene.frame_end
    if not obs:
        return
    with context.temp_override(selected_objects=obs, selected_editable_objects=obs, active_object=obs[0],
                               object=obs[0]):
        if show:
            bpy.ops.object.paths_calculate(display_type='RANGE', range='SCENE')
        else:
            bpy.ops.object.paths_clear(only_selected=False)
    for ob in obs:
        if ob.motion_path is not None:
            ob.motion_path.use_custom_color = True
            ob.motion_path.color = CORRELATED if markerset.normalise(ob["c3d_label"]) in known else UNCORRELATED


def floor(scene, show):
    existing = [o for o in scene.objects if o.get(FLOOR_TAG)]
    if not show:
        for ob in existing:
            mesh = ob.data
            bpy.data.objects.remove(ob, do_unlink=True)
            if mesh.users == 0:
                bpy.data.meshes.remove(mesh)
        return
    if existing:
        return
    h = FLOOR_SIZE / 2
    me = bpy.data.meshes.new("Floor")
    me.from_pydata([(-h, -h, 0), (h, -h, 0), (h, h, 0), (-h, h, 0)], [], [(0, 1, 2, 3)])
    ob = bpy.data.objects.new("Floor", me)
    ob[FLOOR_TAG] = True
    ob.hide_select = True
    scene.collection.objects.link(ob)


def apply(scene, context=None):
    """Show or hide what the settings say (data paths need a context with objects)."""
    s = scene.rotation_points
    for ob in figure_armatures(scene):
        for o in (ob, *ob.children):
            o.hide_viewport = not s.show_figures
            o.hide_render = not s.show_figures
    for ob in scene.objects:
        if "rp_joint" in ob:
            show = s.show_joint_axes if ob.empty_display_type == 'SINGLE_ARROW' else s.show_joint_spheres
            ob.hide_viewport = not show
    floor(scene, s.draw_floor)
    if context is not None:
        data_paths(context, s.show_data_paths)
