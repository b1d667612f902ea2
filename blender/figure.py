"""Figures into the scene: one armature, one rigidly skinned mesh object per segment.

Everything needed to write the figure back (ATM fields, the full MEDIT mesh, tetrahedra) is kept
in custom properties, so ``export`` is lossless.
"""

import json
from pathlib import Path

import bpy
import numpy as np

from ..core import bones, figures
from ..core.errors import CoreError
from ..core.formats import atm, medit
from ..core.formats.atomic import prepare
from .armature import new_armature
from .oprun import Loaded

FIGURE_TAG = "rotation_points_figure"
MESH_STORE = "rotation_points_medit"
SEGMENT_STORE = "rotation_points_segment"


def _scaled(figure, geometries, factor):
    if factor == 1.0:
        return figure, geometries
    segments = []
    for seg in figure.segments:
        joint = seg.joint
        if joint is not None:
            dofs = tuple(atm.Dof(d.kind, d.value * (factor if d.kind == "translation" else 1.0), d.axis,
                                 d.lower * (factor if d.kind == "translation" else 1.0),
                                 d.upper * (factor if d.kind == "translation" else 1.0))
                         for d in joint.dofs)
            joint = atm.Joint(joint.name, joint.center * factor, dofs)
        segments.append(atm.Segment(seg.index, seg.name, seg.mesh_file, seg.mass, seg.transforms,
                                    seg.parent, seg.children, joint))
    for geo in geometries:
        geo.vertices = geo.vertices * factor
        if geo.props is not None:
            geo.props = geo.props.mapped(factor * np.eye(3), np.zeros(3), np.zeros(3))
    return atm.with_segments(figure, segments), geometries


def figure_armatures(scene):
    """Armatures of imported figures in ``scene``."""
    return [o for o in scene.objects if o.type == 'ARMATURE' and o.get(FIGURE_TAG)]


def figure_armature(scene):
    """The scene's first imported figure armature, or None."""
    found = figure_armatures(scene)
    return found[0] if found else None


def target_armature(context, figure_only=False):
    """The armature an operator works on: the active object when it is an armature (an imported
    figure, with ``figure_only``), else the scene's first imported figure; None if neither."""
    ob = context.active_object
    if ob is not None and ob.type == 'ARMATURE' and (ob.get(FIGURE_TAG) or not figure_only):
        return ob
    return figure_armature(context.scene)


def _remove_figures(scene):
    for ob in figure_armatures(scene):
        for child in list(ob.children):
            bpy.data.objects.remove(child, do_unlink=True)
        bpy.data.objects.remove(ob, do_unlink=True)


def _build_armature(context, name, specs, coll):
    bones = []
    for spec in specs:
        y = (spec.tail - spec.head) / np.linalg.norm(spec.tail - spec.head)
        bones.append((spec.name, spec.head, spec.tail, spec.parent, np.cross(spec.x_axis, y)))
    return new_armature(context, name, coll, bones)


def _limit(pb, kind, limits, use_names):
    """A LOCAL-space limit constraint for the axes with (min, max) in ``limits``."""
    if all(lim is None for lim in limits):
        return
    con = pb.constraints.new(kind)
    con.owner_space = 'LOCAL'
    for axis, lim in zip("xyz", limits):
        if lim is not None:
            for use in use_names:
                setattr(con, f"{use}_{axis}", True)
            setattr(con, f"min_{axis}", lim[0])
            setattr(con, f"max_{axis}", lim[1])


def _set_channels(pb, ch):
    pb.rotation_mode = ch.rotation_mode
    pb.lock_rotation = ch.rotation_locks
    pb.lock_location = ch.location_locks
    if ch.rotation_mode == 'QUATERNION':
        pb.lock_rotation_w = False
    else:
        pb.rotation_euler = ch.rotation_values
    pb.location = ch.location_values
    _limit(pb, 'LIMIT_ROTATION', ch.rotation_limits, ("use_limit",))
    _limit(pb, 'LIMIT_LOCATION', ch.location_limits, ("use_min", "use_max"))


def _store_segment(pb, seg):
    """Segment fields that armature and constraints cannot hold, as JSON on the pose bone."""
    data = {"index": seg.index, "mesh_file": seg.mesh_file, "mass": seg.mass,
            "transforms": [[key, list(values)] for key, values in seg.transforms]}
    if seg.joint is not None:
        data["joint"] = {"name": seg.joint.name, "center": seg.joint.center.tolist(),
                         "dofs": [[d.kind, d.value, d.axis.tolist(), d.lower, d.upper]
                                  for d in seg.joint.dofs]}
    pb[SEGMENT_STORE] = json.dumps(data)


def _stored_segment(pb):
    try:
        return json.loads(pb[SEGMENT_STORE])
    except (KeyError, ValueError):
        raise CoreError(f"bone {pb.name!r} carries no figure data (was it imported as a figure?)") from None


def _store_mesh(me, mesh):
    if mesh is None:
        return
    store = {"version": mesh.version, "dimension": mesh.dimension}
    for attr in medit.ARRAY_FIELDS:
        arr = getattr(mesh, attr)
        if attr != "vertices" and len(arr):
            store[attr] = arr.ravel().tolist()
            store[attr + "__cols"] = arr.shape[1] if arr.ndim == 2 else 0
    me[MESH_STORE] = store
    me["rp_vertices_f64"] = mesh.vertices.ravel().tolist()


def _segment_mesh(name, geo, coll, arm_ob, bone, joint_centre):
    me = bpy.data.meshes.new(name)
    v = geo.vertices
    me.from_pydata(v.tolist(), [], geo.triangles.tolist())
    me.validate(verbose=False)
    mesh = geo.mesh
    if mesh is not None and len(mesh.colors) and len(mesh.color_at_vertices):
        rgba = np.ones((len(v), 4), np.float32)
        cols = mesh.colors[mesh.color_at_vertices[:, 1]]
        rgba[mesh.color_at_vertices[:, 0], :cols.shape[1]] = cols
        attr = me.color_attributes.new("Col", 'FLOAT_COLOR', 'POINT')
        attr.data.foreach_set("color", rgba.ravel())
    _store_mesh(me, mesh)
    ob = bpy.data.objects.new(name, me)
    coll.objects.link(ob)
    group = ob.vertex_groups.new(name=bone)
    group.add(list(range(len(v))), 1.0, 'REPLACE')
    mod = ob.modifiers.new("Armature", 'ARMATURE')
    mod.object = arm_ob
    ob.parent = arm_ob
    if geo.props is not None:
        p = geo.props
        ob["rp_volume"], ob["rp_mass"], ob["rp_density"] = p.volume, p.mass, p.density
        ob["rp_center_of_mass"] = p.centre.tolist()
        ob["rp_inertia"] = p.inertia.ravel().tolist()
        ob["rp_inertia_about_joint"] = p.inertia_about(joint_centre).ravel().tolist()
    return ob


def load(context, filepath, *, replace=False, height=0.0, collection=""):
    """Import an ATM figure (or one .mesh/.meshb/.ply as a one-segment figure).

    height: metres; > 0 scales the figure uniformly about the origin to that height.
    collection: put the objects there (created if missing); default a new one named after the
    figure. Returns ``(armature object, warnings)``.
    """
    figure = figures.load(filepath)
    geometries = [figures.segment_geometry(figure, i) for i in range(len(figure.segments))]
    warnings = [w for g in geometries for w in g.warnings]
    if height > 0:
        z = np.concatenate([g.vertices[:, 2] for g in geometries if len(g.vertices)])
        span = float(z.max() - z.min())
        if span <= 0:
            raise CoreError(f"{filepath}: the figure has no height to scale")
        figure, geometries = _scaled(figure, geometries, height / span)
    specs = bones.bone_layout(figure, geometries)
    scene = context.scene
    if replace:
        _remove_figures(scene)
    coll = bpy.data.collections.get(collection) if collection else None
    if coll is None:
        coll = bpy.data.collections.new(collection or figure.name)
        scene.collection.children.link(coll)
    arm_ob = _build_armature(context, figure.name, specs, coll)
    arm_ob[FIGURE_TAG] = True
    arm_ob["rp_figure_name"] = figure.name
    arm_ob["rp_source"] = str(filepath)
    arm_ob["rp_height"] = float(max(np.ptp(np.concatenate([g.vertices[:, 2] for g in geometries])), 0))
    for seg, spec, geo in zip(figure.segments, specs, geometries):
        pb = arm_ob.pose.bones[spec.name]
        ch = bones.channels(seg, spec)
        if not ch.exact:
            warnings.append(f"{seg.name}: freedom axes are not all bone axes; rotation limits not "
                            "set (quaternion rotation)")
        _set_channels(pb, ch)
        _store_segment(pb, seg)
        _segment_mesh(seg.name, geo, coll, arm_ob, spec.name, spec.head)
    return Loaded(arm_ob, warnings)


# ------------------------------------------------------------------------------------- export


def _figure_armature(context):
    found = target_armature(context, figure_only=True)
    if found is None:
        raise CoreError("no imported figure in the scene (import one with Import Figure)")
    return found


def _mesh_from_object(ob, transform):
    """The MEDIT mesh of a segment object, vertices back in the file's coordinates."""
    me = ob.data
    store = me.get(MESH_STORE)
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3).astype(np.float64)
    inv = np.linalg.inv(transform)
    file_co = co @ inv[:3, :3].T + inv[:3, 3]
    mesh = medit.Mesh(vertices=file_co, vertex_refs=np.zeros(len(co), np.int64))
    if store is not None:
        mesh.version, mesh.dimension = int(store["version"]), int(store["dimension"])
        for attr in medit.ARRAY_FIELDS:
            if attr in store and attr != "vertices":
                cols = int(store[attr + "__cols"])
                arr = np.array(store[attr], dtype=np.float64 if attr in ("colors", "normals", "tangents")
                               else np.int64)
                setattr(mesh, attr, arr.reshape(-1, cols) if cols else arr)
        original = np.array(me.get("rp_vertices_f64", []), np.float64).reshape(-1, 3)
        if original.shape == file_co.shape and np.allclose(original, file_co, atol=1e-5, rtol=1e-6):
            mesh.vertices = original
    else:
        me.calc_loop_triangles()
        tri = np.empty(len(me.loop_triangles) * 3, np.int32)
        me.loop_triangles.foreach_get("vertices", tri)
        mesh.triangles = tri.reshape(-1, 3).astype(np.int64)
        mesh.triangles_refs = np.zeros(len(mesh.triangles), np.int64)
    return mesh


def figure_from_armature(arm_ob, path=""):
    """The :class:`core.formats.atm.Figure` an imported armature carries (as it is now), and the
    segment objects by segment index."""
    stored = {pb.name: _stored_segment(pb) for pb in arm_ob.pose.bones}
    bones = sorted(arm_ob.pose.bones, key=lambda pb: stored[pb.name]["index"])
    index = {pb.name: i for i, pb in enumerate(bones)}
    segments, objects = [], {}
    for i, pb in enumerate(bones):
        data = stored[pb.name]
        transforms = tuple((key, tuple(values)) for key, values in data["transforms"])
        joint = None
        if "joint" in data:
            j = data["joint"]
            dofs = tuple(atm.Dof(kind, value, np.array(axis, float), lo, hi)
                         for kind, value, axis, lo, hi in j["dofs"])
            joint = atm.Joint(j["name"], np.array(j["center"], float), dofs)
        parent = index[pb.parent.name] if pb.parent is not None else None
        children = tuple(index[c.name] for c in sorted(pb.children, key=lambda c: index[c.name]))
        mesh_file = data["mesh_file"]
        if Path(mesh_file).suffix.lower() not in figures.MESH_SUFFIXES:
            mesh_file = Path(mesh_file).stem + ".mesh"
        segments.append(atm.Segment(i, pb.name, mesh_file, float(data["mass"]), transforms, parent,
                                    children, joint))
        objs = _segment_objects(arm_ob, pb.name)
        if objs:
            objects[i] = objs[0]
    name = str(arm_ob.get("rp_figure_name", arm_ob.name)).replace(" ", "_")
    return atm.Figure(name=name, segments=tuple(segments), path=str(path)), objects


def export(context, filepath):
    """Write the scene's figure as ATM (``filepath``) plus its MESH files beside it."""
    arm_ob = _figure_armature(context)
    path = Path(filepath)
    figure, objects = figure_from_armature(arm_ob, path)
    meshes = {}
    for seg in figure.segments:
        if seg.index not in objects:
            raise CoreError(f"segment {seg.name!r} has no mesh object skinned to it")
        meshes[seg.mesh_file] = _mesh_from_object(objects[seg.index], seg.mesh_matrix())
    prepare(path)
    for file, mesh in meshes.items():
        medit.write(path.parent / file, mesh)
    atm.write(path, figure)
    return figure


def _segment_objects(arm_ob, bone):
    return [o for o in arm_ob.children if o.type == 'MESH' and bone in o.vertex_groups]


def reshape(arm_ob, moves):
    """Move each segment's meshes and stored figure data with its bone's new rest.

    moves: {bone name: (old head (3,), new head (3,), map (3, 3))} in armature space; every
    vertex v of the segment becomes ``new + map @ (v - old)``; its joint centre, float64
    vertices and mass properties follow, so Export Figure writes the subject's figure."""
    from ..core.maths.geometry import MassProperties
    for name, (old, new, M) in moves.items():
        pb = arm_ob.pose.bones[name]
        data = _stored_segment(pb)
        if "joint" in data:
            data["joint"]["center"] = (new + M @ (np.array(data["joint"]["center"], float) - old)).tolist()
        pb[SEGMENT_STORE] = json.dumps(data)
        T = atm.Segment(0, name, "", 0.0, tuple((k, tuple(v)) for k, v in data["transforms"]), None, (),
                        None).mesh_matrix()
        for ob in _segment_objects(arm_ob, name):
            me = ob.data
            co = np.empty(len(me.vertices) * 3, np.float32)
            me.vertices.foreach_get("co", co)
            co = co.reshape(-1, 3).astype(np.float64)
            me.vertices.foreach_set("co", (new + (co - old) @ M.T).astype(np.float32).ravel())
            me.update()
            original = np.array(me.get("rp_vertices_f64", []), np.float64).reshape(-1, 3)
            if len(original):
                blender_co = original @ T[:3, :3].T + T[:3, 3]
                moved = new + (blender_co - old) @ M.T
                inv = np.linalg.inv(T)
                me["rp_vertices_f64"] = (moved @ inv[:3, :3].T + inv[:3, 3]).ravel().tolist()
            if "rp_volume" in ob:
                props = MassProperties(float(ob["rp_volume"]), float(ob["rp_mass"]), float(ob["rp_density"]),
                                       np.array(ob["rp_center_of_mass"], float),
                                       np.array(ob["rp_inertia"], float).reshape(3, 3)).mapped(M, old, new)
                ob["rp_volume"], ob["rp_density"] = props.volume, props.density
                ob["rp_center_of_mass"] = props.centre.tolist()
                ob["rp_inertia"] = props.inertia.ravel().tolist()
                ob["rp_inertia_about_joint"] = props.inertia_about(new).ravel().tolist()
