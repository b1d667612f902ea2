"""Bake a solve to bones: a new armature whose bone heads are the solved joint centres, or the
imported figure's armature turned so each segment follows the data. Keys are written in bulk.
"""

import bpy
import numpy as np

from ..core import angles, quaternions
from ..core.kinematics import decompose
from . import anim
from .armature import new_armature


def _root_head(solved, take_index):
    """(F, 3) world position of the root segment's joint centre: the figure's rest offset in the
    root marker frame carried by the data (the frame's origin where the rest frame is unknown)."""
    sol = solved.solution
    root = solved.figure.root
    take = sol.takes[take_index]
    o, A = take.origins[:, root.index], take.axes[:, root.index]
    B = sol.rest_axes[root.index]
    rest_origin = sol.rest_origins[root.index] if sol.rest_origins is not None else np.full(3, np.nan)
    if np.isfinite(B).all() and np.isfinite(rest_origin).all() and root.joint is not None:
        offset = B.T @ (root.joint.center - rest_origin)
        return o + np.einsum("fij,j->fi", A, offset)
    return o


def heads(solved, take_index=0):
    """(F, S, 3) world head of every segment's bone: its solved joint centre (root: above)."""
    sol = solved.solution
    take = sol.takes[take_index]
    out = np.full(take.origins.shape, np.nan)
    out[:, solved.figure.root.index] = _root_head(solved, take_index)
    for k, j in enumerate(sol.joints):
        out[:, solved.figure.segment(j.segment).index] = take.centres[:, k]
    return out


def _posed_channels(rest, posed, parents, order):
    """Per bone (location (F, 3), quaternion (F, 4)) of matrix_basis, parents first.

    Each bone's channels are rounded to float32 (what an F-curve stores) and its posed matrix is
    rebuilt from the rounded values before its children are solved, so rounding does not
    accumulate down the chain: every head lands on its target to float32 precision."""
    inv = np.linalg.inv
    frames = len(posed)
    actual = np.empty_like(posed)
    out = [None] * len(parents)
    for s in order:
        p = parents[s]
        ref = np.broadcast_to(rest[s], posed[:, s].shape) if p is None else actual[:, p] @ (inv(rest[p]) @ rest[s])
        basis = inv(ref) @ posed[:, s]
        loc = basis[:, :3, 3].astype(np.float32).astype(np.float64)
        q = quaternions.continuous(quaternions.from_matrices(basis[:, :3, :3]))
        q = q.astype(np.float32).astype(np.float64)
        m = np.zeros((frames, 4, 4))
        ok = np.isfinite(q).all(axis=1) & np.isfinite(loc).all(axis=1)
        m[ok, :3, :3] = quaternions.to_matrices(q[ok])
        m[:, :3, 3] = loc
        m[:, 3, 3] = 1.0
        m[~ok] = np.nan
        actual[:, s] = ref @ m
        out[s] = (loc, q)
    return out


def _new_armature(context, solved, name, head0, Q0):
    fig = solved.figure
    bones = []
    for seg in fig.segments:
        h = head0[seg.index]
        if seg.children and np.isfinite(head0[seg.children[0]]).all():
            t = head0[seg.children[0]]
        else:
            t = h + Q0[seg.index] @ np.array([0, 0, -0.1])
        if np.linalg.norm(t - h) < 1e-3:
            t = h + np.array([0, 0, 0.05])
        parent = fig.segments[seg.parent].name if seg.parent is not None else None
        bones.append((seg.name, h, t, parent, None))
    return new_armature(context, name, context.scene.collection, bones)


def _write_pose(ob, action_name, frames, channels):
    """Bulk location and quaternion keys of every bone (pose-bone order) from
    :func:`_posed_channels`."""
    fcurves = anim.fcurves_for(ob, action_name)
    for pb, (loc, q) in zip(ob.pose.bones, channels):
        ok = np.isfinite(loc).all(axis=1) & np.isfinite(q).all(axis=1)
        pb.rotation_mode = 'QUATERNION'
        if not ok.any():
            continue
        path = f'pose.bones["{bpy.utils.escape_identifier(pb.name)}"]'
        for i in range(3):
            anim.write_keys(fcurves, f"{path}.location", i, frames[ok], loc[ok, i])
        for i in range(4):
            anim.write_keys(fcurves, f"{path}.rotation_quaternion", i, frames[ok], q[ok, i])
    return fcurves


def bake_new(context, solved, take_index=0):
    """A new armature from the solved skeleton: every frame, each bone's world head is the
    solved joint centre. Returns the armature object."""
    sol = solved.solution
    frames = solved.frames[take_index]
    fig = solved.figure
    H = heads(solved, take_index)
    Q = angles.segment_rotations(sol, take_index, reference="frame")
    t0 = sol.reference_frame
    head0 = H[t0]
    for s in range(len(fig.segments)):
        if not np.isfinite(head0[s]).all():
            finite = np.flatnonzero(np.isfinite(H[:, s]).all(axis=1))
            head0[s] = H[finite[0], s] if finite.size else 0.0
    Q0 = np.where(np.isfinite(Q[t0]), Q[t0], np.eye(3))
    name = f"{solved.takes[take_index]} Skeleton"
    ob = _new_armature(context, solved, name, head0, Q0)
    ob["rp_baked_from"] = solved.takes[take_index]
    bones = ob.data.bones
    order = [fig.segment(pb.name).index for pb in ob.pose.bones]
    rest = np.stack([np.array(bones[fig.segments[s].name].matrix_local) for s in order])
    posed = np.full((len(frames), len(order), 4, 4), np.nan)
    for k, s in enumerate(order):
        posed[:, k, :3, :3] = Q[:, s] @ rest[k, :3, :3]
        posed[:, k, :3, 3] = H[:, s]
        posed[:, k, 3] = [0, 0, 0, 1]
    pos_index = {s: k for k, s in enumerate(order)}
    parents = [None if fig.segments[s].parent is None else pos_index[fig.segments[s].parent] for s in order]
    preorder = [pos_index[seg.index] for seg in fig.preorder()]
    channels = _posed_channels(rest, posed, parents, preorder)
    _write_pose(ob, f"{solved.takes[take_index]}|{name}", frames, channels)
    _replace_earlier(ob, name)
    return ob


def _replace_earlier(ob, name):
    """Baking a take to a new armature again replaces the armature it made before (removed only
    now that the new one is complete, so a failed bake keeps it)."""
    for old in [o for o in bpy.data.objects if o is not ob and o.type == 'ARMATURE'
                and o.get("rp_baked_from") == ob["rp_baked_from"]]:
        data, action = old.data, (old.animation_data.action if old.animation_data else None)
        bpy.data.objects.remove(old, do_unlink=True)
        if data.users == 0:
            bpy.data.armatures.remove(data)
        if action is not None and action.users == 0:
            bpy.data.actions.remove(action)
    ob.name = ob.data.name = name


def bake_figure(context, solved, arm_ob, take_index=0, calibration="REFERENCE"):
    """Turn the figure's bones so each segment follows the data, within its freedoms.

    calibration 'REFERENCE': the figure's rest pose is the data's pose at the reference frame
    (a constant offset per bone taken there); 'FIGURE': the data's segment frames at the
    figure's rest pose come from the marker set's positions. The root's location follows the
    root joint; Euler bones get their DOF angles, locked channels stay untouched.
    """
    sol = solved.solution
    frames = solved.frames[take_index]
    fig = solved.figure
    reference = reference_of(calibration)
    arm_ob["rp_calibration"] = calibration
    local = angles.local_rotations(sol, fig, take_index, reference)
    fcurves = anim.fcurves_for(arm_ob, f"{solved.takes[take_index]}|{arm_ob.name}")
    H = heads(solved, take_index)
    for seg in fig.segments:
        pb = arm_ob.pose.bones.get(seg.name)
        if pb is None:
            continue
        bone = arm_ob.data.bones[seg.name]
        G = np.array(bone.matrix_local.to_3x3())
        R = local[seg.index]
        ok = np.isfinite(R).all(axis=(1, 2))
        path = f'pose.bones["{bpy.utils.escape_identifier(seg.name)}"]'
        if pb.rotation_mode == 'QUATERNION' or seg.joint is None or not seg.joint.rotations:
            L = np.einsum("ji,fjk,kl->fil", G, R[ok], G)
            q = quaternions.continuous(quaternions.from_matrices(L))
            if pb.rotation_mode == 'QUATERNION':
                for i in range(4):
                    anim.write_keys(fcurves, f"{path}.rotation_quaternion", i, frames[ok], q[:, i])
        else:
            axes = np.stack([d.axis for d in seg.joint.rotations])
            values = decompose(R[ok], axes)
            for k, dof in enumerate(seg.joint.rotations):
                local_axis = G.T @ dof.axis
                i = int(np.argmax(np.abs(local_axis)))
                anim.write_keys(fcurves, f"{path}.rotation_euler", i, frames[ok],
                                np.sign(local_axis[i]) * values[:, k])
        if seg.parent is None:
            h = H[:, seg.index]
            good = np.isfinite(h).all(axis=1)
            loc = (h[good] - np.array(bone.head_local)) @ G
            for i in range(3):
                if not pb.lock_location[i]:
                    anim.write_keys(fcurves, f"{path}.location", i, frames[good], loc[:, i])
    return arm_ob


def reference_of(calibration):
    """The angle reference of a bake calibration ('REFERENCE' or 'FIGURE')."""
    if calibration not in ("REFERENCE", "FIGURE"):
        raise ValueError(f"calibration must be 'REFERENCE' or 'FIGURE', got {calibration!r}")
    return "frame" if calibration == "REFERENCE" else "figure"

