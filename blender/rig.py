"""Bake onto the user's own armature: read it as a core Rig, find or read its bone map, pose it
with :func:`core.maths.onto_rig.rig_pose`, and write the keys in bulk. The rig's constraints,
drivers and unmapped bones are left as they were."""

import re
from dataclasses import dataclass

import bpy
import numpy as np

from ..core.errors import CoreError
from ..core.formats import bone_map as bone_map_file
from ..core.maths import bone_map, onto_rig, retarget
from ..core.model.rig import BoneMap, Rig
from . import anim
from .bake import armature_rest, write_bone
from .figure import figure_armature
from .oprun import QUIET

BAKED = "rotation_points_rig_bake"
"""Marks an action a rig bake wrote (a re-bake replaces it; the user's own actions are kept)."""

SETS_ROTATION = {'COPY_TRANSFORMS', 'COPY_ROTATION', 'CHILD_OF', 'DAMPED_TRACK', 'TRACK_TO', 'LOCKED_TRACK',
                 'ARMATURE', 'ACTION', 'STRETCH_TO'}
"""Constraint types that set a bone's rotation: a bake onto such a bone would be overridden."""


@dataclass(frozen=True)
class RigBakeReport:
    """What a bake onto the user's armature did.

    Attributes
    ----------
    bones : int
        Bones keyed.
    frames : int
    leg_ratio : float
        The rig's leg length over the subject's (the root's travel scale).
    bone_map : BoneMap
        The map used.
    unmapped : list of str
        Bones left at their rest pose.
    segments : list of str
        Figure segments no bone carries.
    kept : str or None
        The armature's own action, kept with a fake user.
    switched : list of str
        Rigify limb property bones whose IK/FK switch the bake keys to FK (the FK controls it
        keys drive the limb only then).
    """

    bones: int
    frames: int
    leg_ratio: float
    bone_map: BoneMap
    unmapped: list
    segments: list
    kept: str = None
    switched: list = ()


def armature_object(name):
    """The armature object of that name.

    Raises
    ------
    CoreError
        When there is none.
    """
    ob = bpy.data.objects.get(name) if name else None
    if ob is None or ob.type != 'ARMATURE':
        raise CoreError(f"no armature named {name!r} (give armature=<an armature object's name>)")
    return ob


def rig_of(ob):
    """The armature at rest as a core Rig (bones parents first)."""
    bones = ob.data.bones
    order = []

    def visit(bone):
        order.append(bone)
        for child in bone.children:
            visit(child)
    for bone in bones:
        if bone.parent is None:
            visit(bone)
    index = {b.name: k for k, b in enumerate(order)}
    pose = ob.pose.bones
    constrained = tuple(any(c.type in SETS_ROTATION and c.enabled and c.influence > 0
                            for c in pose[b.name].constraints) for b in order)
    return Rig(ob.name, tuple(b.name for b in order),
               tuple(index[b.parent.name] if b.parent is not None else None for b in order),
               np.array([b.head_local[:] for b in order]).reshape(-1, 3),
               np.array([b.tail_local[:] for b in order]).reshape(-1, 3),
               np.array([np.array(b.matrix_local.to_3x3()) for b in order]).reshape(-1, 3, 3),
               np.array(ob.matrix_world), constrained)


def scene_map(scene, ob):
    """The bone map the panel holds for this armature (the user may have changed a bone), or None."""
    settings = scene.rotation_points
    if settings.rig_name != ob.name or not len(settings.bone_map):
        return None
    return BoneMap(ob.name, {item.segment: (item.bone or None) for item in settings.bone_map},
                   {item.segment: item.found for item in settings.bone_map})


def mapping(context, figure, ob, path=""):
    """The bone map of ``ob``: the file at ``path``, else the panel's for it, else found.

    Raises
    ------
    CoreError
        An unreadable map, or a rig it cannot drive (:class:`core.maths.bone_map.Unmappable`).
    """
    rig = rig_of(ob)
    if path:
        found = bone_map_file.read(bpy.path.abspath(path))
        full = {s.name: found.bones.get(s.name) for s in figure.segments}
        found = BoneMap(found.armature, {**full, **found.bones}, found.found, found.path)
    else:
        found = scene_map(context.scene, ob) or bone_map.find(rig, figure)
    bone_map.check(rig, figure, found)
    return rig, found


def show_map(scene, ob, found):
    """Put a bone map in the panel's list for this armature."""
    settings = scene.rotation_points
    settings.rig_name = ob.name
    settings.bone_map.clear()
    for segment, bone in found.bones.items():
        item = settings.bone_map.add()
        item.segment, item.bone, item.found = segment, bone or "", found.found.get(segment, "")


def _figure_rest(context, figure):
    """The figure's rest in world space: the scene's imported figure, else as Add Figure builds it."""
    arm = figure_armature(context.scene)
    if arm is None or any(seg.name not in arm.data.bones for seg in figure.segments):
        return onto_rig.figure_rest(figure)
    rest = armature_rest(arm, figure)
    W = np.array(arm.matrix_world)
    R = W[:3, :3] / np.linalg.norm(W[:3, :3], axis=0)
    return retarget.Rest(rest.heads @ W[:3, :3].T + W[:3, 3], rest.tails @ W[:3, :3].T + W[:3, 3], R @ rest.matrices)


def bake_rig(context, solved, armature, bone_map_path="", take_index=0, calibration="REFERENCE", progress=QUIET):
    """Bake the solve onto the user's armature ``armature`` (object name).

    Returns ``(object, RigBakeReport)``. Nothing is written when the rig cannot be mapped or posed.
    """
    ob = armature_object(armature)
    fig = solved.figure
    progress.stage(f"mapping {ob.name}'s bones")
    rig, found = mapping(context, fig, ob, bone_map_path)
    progress.stage(f"posing {len(rig.bones)} bones")
    progress.steps = 2 + len(found.mapped()) + 2 * len(rig.bones)
    pose = onto_rig.rig_pose(fig, solved.solution, _figure_rest(context, fig), rig, found, take_index, calibration,
                             progress.step)
    rest4 = np.zeros((len(rig.bones), 4, 4))
    rest4[:, :3, :3], rest4[:, :3, 3], rest4[:, 3, 3] = rig.matrices, rig.heads, 1.0
    pbs = [ob.pose.bones[name] for name in rig.bones]
    channels = retarget.pose_channels(rest4, pose.posed, list(rig.parents), [pb.rotation_mode for pb in pbs],
                                      locations=[b == pose.root for b in range(len(rig.bones))], step=progress.step)
    frames = solved.frames[take_index]
    name = f"{solved.takes[take_index]}|{ob.name}"
    kept = _keep_users_action(ob)
    fcurves = anim.fcurves_for(ob, name)
    progress.stage("writing keys")
    for pb, ch in zip(pbs, channels):
        write_bone(fcurves, pb, ch, frames, clamp=False)
        progress.step()
    switched = rigify_switches(ob, [b for b, ch in zip(rig.bones, channels) if ch["keyed"].any()])
    for bone in switched:
        anim.write_keys(fcurves, f'pose.bones["{bone}"]["{IK_FK}"]', 0, frames[:1], [FK], interpolation="CONSTANT")
    action = anim.action_of(ob)
    action[BAKED] = True
    action.name = name
    show_map(context.scene, ob, found)
    keyed = [b for b, ch in zip(rig.bones, channels) if ch["keyed"].any()]
    report = RigBakeReport(len(keyed), len(frames), pose.leg_ratio, found, [b for b in rig.bones if b not in keyed],
                           [s for s, b in found.bones.items() if b is None], kept, switched)
    return ob, report


IK_FK = "IK_FK"
"""Rigify's limb switch, a custom property of the limb's property bone ("thigh_parent.L"): its ORG
bones copy the FK chain and then the IK chain with influence 1 - IK_FK (0: IK, Rigify's default)."""
FK = 1.0
_RIGIFY_PARENT = re.compile(r"^(?P<stem>.+)_parent(?P<side>\.[LR](?:\.\d+)?)?$")


def rigify_switches(ob, keyed):
    """The Rigify limb property bones of ``ob`` whose FK controls are among the ``keyed`` bones
    ("thigh_parent.L" for "thigh_fk.L"): sorted names."""
    keyed = set(keyed)
    out = []
    for pb in ob.pose.bones:
        found = _RIGIFY_PARENT.match(pb.name)
        if IK_FK in pb.keys() and found and f"{found['stem']}_fk{found['side'] or ''}" in keyed:
            out.append(pb.name)
    return sorted(out)


def _keep_users_action(ob):
    """The armature's own action (not a bake of ours), given a fake user so the bake's action
    replacing it does not orphan it; its name, or None."""
    action = anim.action_of(ob)
    if action is None or action.get(BAKED):
        return None
    action.use_fake_user = True
    return action.name


def warnings(report):
    """A rig bake's warnings: segments with no bone, bones left at rest."""
    out = []
    if report.kept:
        out.append(f"the armature's action {report.kept!r} is kept (with a fake user); the bake is a new action")
    if report.switched:
        out.append(f"the bake keys the IK/FK switch to FK on {', '.join(report.switched)} (Rigify's limbs follow "
                   "the FK controls it keys only then)")
    if report.segments:
        out.append(f"no bone carries {', '.join(report.segments)}: not baked")
    if report.unmapped:
        listed = ", ".join(report.unmapped[:12]) + (" ..." if len(report.unmapped) > 12 else "")
        out.append(f"{len(report.unmapped)} bones keep their rest pose: {listed}")
    return out


def summary(ob, report):
    """The one INFO line of a rig bake."""
    return (f"Baked onto {ob.name}: {report.bones} bones x {report.frames} frames, the root's travel "
            f"x{report.leg_ratio:.2f} (leg lengths)")


def details(report):
    """Info-log lines of a rig bake: each segment's bone and how it was found."""
    found = report.bone_map
    return [f"{segment}: {bone or '-'} ({found.found.get(segment) or 'by hand'})"
            for segment, bone in found.bones.items()]


def save_map(context, figure, ob, filepath):
    """Write the armature's bone map (the panel's, else found) to ``filepath``."""
    _, found = mapping(context, figure, ob)
    bone_map_file.write(bpy.path.abspath(filepath), found)
    return found
