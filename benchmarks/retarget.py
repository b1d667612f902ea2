"""Bake Figure against the solved skeleton on real captures, in bpy (printed, never asserted).

Per capture in ../shared/data/c3d (the CMU subject-85 takes, the Plug-in Gait captures, the Helen
Hayes jump and IST's landmark walk), the bundled figure is baked with its defaults; then, every
10th frame, Blender's evaluated pose is compared with the solve: each bone's head against its
solved joint centre (mm) and each bone's direction against the solved direction to its first
child's centre (degrees); median and worst over bones and frames. Also: keys outside the figure's
rotation limits, the bake's time, and the round trips: the bake exported as FBX and BVH and read
back with Blender's own importers (their defaults; BVH Z-up), worst head distance over every bone
at the sampled frames (mm), for the figure and for Bake New's data skeleton (which has no skinned
mesh, so no FBX bind pose).

    .venv/bpy-4.5/bin/python benchmarks/retarget.py [--data DIR] [--every N]
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "blender"))
import rig  # noqa: E402

home = rig.scratch_home()
import bpy  # noqa: E402

ext = rig.enable_extension(home)

CAPTURES = ("cmu_85_02.c3d", "cmu_85_12.c3d", "c3dio_Sample03_gait-pig-nz.c3d",
            "c3dio_Sample23_Vicon_analysis.c3d", "ioanim_sample00_Vicon_pyCGM2_CGM24_Walking01.c3d",
            "tsal_FMC_MH0222_BP06.c3d", "tsal_MH_MH_Dynamic_BF08.c3d", "ioanim_sample00_MAC_Sample_Jump2.c3d",
            "ioanim_sample00_IST_Gait_with_EMG.c3d")


def measure(solved, arm, every):
    """Head distances (m) and direction errors (degrees) of the evaluated pose over sampled frames."""
    fig = solved.figure
    H = ext.blender.bake.heads(solved)
    frames = solved.frames[0]
    world = np.array(arm.matrix_world)
    heads, angles = [], []
    for f in range(0, len(frames), every):
        bpy.context.scene.frame_set(int(frames[f]))
        for seg in fig.segments:
            pb = arm.pose.bones.get(seg.name)
            if pb is None or not np.isfinite(H[f, seg.index]).all():
                continue
            head = world[:3, :3] @ np.array(pb.head) + world[:3, 3]
            heads.append(np.linalg.norm(head - H[f, seg.index]))
            if seg.children and np.isfinite(H[f, seg.children[0]]).all():
                want = H[f, seg.children[0]] - H[f, seg.index]
                got = world[:3, :3] @ (np.array(pb.tail) - np.array(pb.head))
                c = want @ got / (np.linalg.norm(want) * np.linalg.norm(got))
                angles.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.array(heads), np.array(angles)


def _heads(ob, frames):
    """(len(frames), bones, 3) world head positions of ``ob``'s pose bones, in bone-name order."""
    names = sorted(pb.name for pb in ob.pose.bones)
    out = np.empty((len(frames), len(names), 3))
    for i, f in enumerate(frames):
        bpy.context.scene.frame_set(int(f))
        world = np.array(ob.matrix_world)
        out[i] = [world[:3, :3] @ np.array(ob.pose.bones[n].head) + world[:3, 3] for n in names]
    return out


def round_trips(arm, frames):
    """Worst head distance (m) of the FBX and the BVH round trip over ``frames``."""
    want = _heads(arm, frames)
    worst = []
    with tempfile.TemporaryDirectory() as tmp:
        for ext_, export, load in (
                (".fbx", bpy.ops.rotation_points.export_fbx,
                 lambda p: bpy.ops.import_scene.fbx(filepath=p, automatic_bone_orientation=False)),
                (".bvh", bpy.ops.rotation_points.export_bvh,
                 lambda p: bpy.ops.import_anim.bvh(filepath=p, frame_start=1, use_fps_scale=False,
                                                   rotate_mode='NATIVE', axis_forward='Y', axis_up='Z'))):
            path = str(Path(tmp) / f"take{ext_}")
            bpy.context.view_layer.objects.active = arm
            export(filepath=path)
            before = set(bpy.data.objects)
            load(path)
            back = next(o for o in bpy.data.objects if o not in before and o.type == 'ARMATURE')
            worst.append(np.linalg.norm(_heads(back, frames) - want, axis=2).max())
            bpy.data.objects.remove(back)
    return worst


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "c3d")
    parser.add_argument("--every", type=int, default=10)
    args = parser.parse_args()
    print(f"bpy {bpy.app.version_string}: Bake Figure against the solve (every {args.every}th frame)")
    print(f"{'capture':52s} {'head med':>8s} {'max mm':>8s} {'dir med':>8s} {'max deg':>8s} "
          f"{'bake ms':>8s} {'fbx mm':>7s} {'bvh mm':>7s} {'new fbx':>7s} {'new bvh':>7s}  outside limits")
    for name in CAPTURES:
        path = args.data / name
        if not path.exists():
            print(f"{name:52s} absent")
            continue
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.rotation_points.import_figure(filepath=str(rig.ASSETS / "human16.atm"))
        bpy.ops.rotation_points.import_c3d(filepath=str(path))
        if bpy.ops.rotation_points.solve() != {'FINISHED'}:
            print(f"{name:52s} solve failed")
            continue
        arm = ext.blender.figure.figure_armature(bpy.context.scene)
        t = time.perf_counter()
        bpy.ops.rotation_points.bake(target='FIGURE')
        ms = (time.perf_counter() - t) * 1e3
        solved = ext.blender.workflow.last(bpy.context)
        heads, angles = measure(solved, arm, args.every)
        outside = arm.get("rp_outside_limits", "")
        sampled = solved.frames[0][::args.every * 10]
        trips = round_trips(arm, sampled)
        bpy.ops.rotation_points.bake(target='NEW')
        trips += round_trips(next(o for o in bpy.data.objects if o.get("rp_baked_from")), sampled)
        print(f"{name:52s} {np.median(heads) * 1e3:8.1f} {heads.max() * 1e3:8.1f} "
              f"{np.median(angles):8.1f} {angles.max():8.1f} {ms:8.0f} "
              + " ".join(f"{t * 1e3:7.3f}" for t in trips) + f"  {outside}")
    rig.disable_extension()


main()
