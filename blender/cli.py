"""``blender --background --command rotation_points <subcommand> ...``

Subcommands: ``import`` (C3D files into the scene, optionally saved as .blend), ``run`` (import,
solve, bake, expansions and exports in one go) and ``demo`` (``run`` on the embedded default).
Exit status 0 on success, 2 on bad input, 1 on any other failure.
"""

import sys
from pathlib import Path

import bpy

from ..core.cli import Parser, progress
from ..core.errors import CoreError
from ..core.files import ASSETS
from ..core.formats import c3d
from ..core.formats.atomic import prepare
from ..core.synthetic import synth
from . import markers
from .transaction import rollback

_handle = None


def parser():
    p = Parser(prog="blender --command rotation_points",
                description="Rotation Points from the command line.")
    sub = p.add_subparsers(dest="command", required=True)
    imp = sub.add_parser("import", help="import C3D captures as animated empties")
    imp.add_argument("captures", nargs="+", help="C3D files")
    imp.add_argument("--out", help="save the scene to this .blend file")
    imp.add_argument("--units", choices=sorted(markers.UNIT_ITEMS), default="AUTO")
    imp.add_argument("--rate", type=float, default=0.0, help="override the frame rate (Hz)")
    imp.add_argument("--rate-scale", type=float, default=1.0, help="multiply the frame rate")
    imp.add_argument("--scale", type=float, default=1.0, help="global scale")
    imp.add_argument("--start-frame", type=int, default=1)
    imp.add_argument("--keep-scene-rate", action="store_true",
                     help="keep the scene's frame rate; keys go at the capture's times")
    imp.add_argument("--residual-limit", type=float, default=0.0, help="metres; 0 keeps all")
    imp.add_argument("--hide-invalid", action="store_true", help="the same as --gaps HIDE")
    imp.add_argument("--gaps", choices=("HIDE", "HOLD", "BRIDGE"), default="HIDE",
                     help="how a marker looks while its samples are missing")
    imp.add_argument("--analog", action="store_true", help="import analog channels")
    imp.add_argument("--no-events", action="store_true")
    run = sub.add_parser("run", help="import, solve, bake, expansions and exports in one go")
    _run_args(run)
    demo = sub.add_parser("demo", help="the whole pipeline on the embedded default")
    demo.add_argument("--out", default="out/demo", help="output folder")
    demo.add_argument("--frames", type=int, default=960, help="frames of the synthetic capture")
    demo.add_argument("--no-render", action="store_true", help="skip the picture")
    return p


def _run_args(run):
    run.add_argument("capture", help="C3D file")
    run.add_argument("--figure", help="ATM figure (default: the bundled human16)")
    run.add_argument("--markerset", help="marker set (default: the bundled set that fits the labels)")
    run.add_argument("--correlation", help="marker association file (default: match labels)")
    run.add_argument("--out", help="save the scene to this .blend")
    run.add_argument("--bvh", help="BVH of the baked figure")
    run.add_argument("--fbx", help="FBX of the baked figure")
    run.add_argument("--c3d", help="C3D of the capture plus the solved joint centres")
    run.add_argument("--motion", help="motion file of the Taylor expansions")
    run.add_argument("--data", help="joint-angle CSV")
    run.add_argument("--taylor-window", type=float, default=0.0,
                     help="seconds per expansion window (default 0.5 when --motion is given)")
    run.add_argument("--calibration", choices=("REFERENCE", "FIGURE"), default="REFERENCE",
                     help="bake calibration: the most rest-like frame, or the marker set's rest positions")
    run.add_argument("--limits", choices=("KEEP", "CLAMP"), default="KEEP",
                     help="keys outside the figure's rotation limits: kept as solved (default), or clamped")
    run.add_argument("--keep-proportions", action="store_true",
                     help="bake onto the figure as it is, without scaling it to the subject")


def _save(path, backup=True):
    """Save the scene as ``path`` (a .blend1 backup of an old file unless ``backup`` is False);
    the user's save-versions preference is left as it was."""
    path = Path(path).resolve()
    prepare(path)
    prefs = bpy.context.preferences.filepaths
    versions = prefs.save_version
    prefs.save_version = 1 if backup else 0
    try:
        bpy.ops.wm.save_as_mainfile(filepath=str(path), check_existing=False)
    except RuntimeError as exc:
        raise CoreError(f"{path}: cannot write: {_report(exc)}") from None
    finally:
        prefs.save_version = versions
    progress(f"saved {path}")


def _import(args):
    context = bpy.context
    with rollback(context):
        collections, warnings = markers.load(
            context, files=[{"name": str(Path(p).resolve())} for p in args.captures],
            directory="", units=args.units, rate=args.rate, rate_scale=args.rate_scale,
            global_scale=args.scale, start_frame=args.start_frame,
            use_scene_rate=not args.keep_scene_rate, residual_limit=args.residual_limit,
            hide_invalid=args.hide_invalid, gaps=args.gaps, import_analog=args.analog,
            import_events=not args.no_events)
    from . import oprun
    for w in warnings:
        oprun.WARNINGS.append(w)
        progress(f"warning: {w}")
    for coll in collections:
        progress(f"imported {coll.name}: {len(coll.objects)} markers")
    if args.out:
        _save(args.out)


class OperatorBug(Exception):
    """An operator failed with a Python traceback: a bug, not bad input."""


def _report(exc):
    """An operator's error text without Blender's 'Error: ' or 'Operator ... .poll() ' lead."""
    text = str(exc).replace("Error: ", "", 1).strip()
    if text.startswith("Operator bpy.ops.") and ".poll() " in text:
        text = text.split(".poll() ", 1)[1]
    return text


def _op(name, **kwargs):
    """Call ``bpy.ops.rotation_points.<name>``: its ERROR report becomes a CoreError (bad input);
    a traceback in it, an :class:`OperatorBug`."""
    try:
        getattr(bpy.ops.rotation_points, name)(**kwargs)
    except RuntimeError as exc:
        text = _report(exc)
        if "Traceback (most recent call last)" in text:
            raise OperatorBug(text) from None
        raise CoreError(text) from None


def pipeline(args):
    """import figure + capture, solve, bake, expansions, exports; returns the cached solve."""
    from . import workflow
    scene = bpy.context.scene
    markerset = str(Path(args.markerset).resolve()) if args.markerset else ""
    correlation = str(Path(args.correlation).resolve()) if args.correlation else ""
    figure = Path(args.figure).resolve() if args.figure else ASSETS / "human16.atm"
    _op("import_figure", filepath=str(figure), replace=True)
    progress(f"figure {figure.name}")
    _op("import_c3d", filepath=str(Path(args.capture).resolve()))
    progress(f"capture {Path(args.capture).name}")
    _op("solve", markerset=markerset, correlation=correlation,
        markerset_dir=str(Path(markerset).parent) if markerset else "")
    solved = workflow.last(bpy.context)
    for j in solved.solution.joints:
        progress(f"  {j.name:14s} {j.kind:7s} std error {j.std_error * 1000:6.2f} mm"
                  + (f"  ({'; '.join(j.warnings)})" if j.warnings else ""))
    _op("bake", target='FIGURE', calibration=args.calibration, limits=args.limits,
        retarget=not args.keep_proportions)
    window = args.taylor_window or (0.5 if args.motion else 0.0)
    if window > 0:
        _op("fit_taylor", freedoms='ALL', whole_take=True, window=window)
        progress(f"Taylor expansions over {window:g} s windows")
    for flag, name in (("bvh", "export_bvh"), ("fbx", "export_fbx"), ("c3d", "export_c3d"),
                       ("motion", "save_motion"), ("data", "save_data")):
        path = getattr(args, flag)
        if path:
            if flag in ("bvh", "fbx"):
                bpy.context.view_layer.objects.active = workflow.figure_armature(scene)
            _op(name, filepath=str(Path(path).resolve()))
            progress(f"wrote {path}")
    if args.out:
        _save(args.out)
    return solved


def _run(args):
    pipeline(args)


def _demo(args):
    import json

    import numpy as np

    from ..core.formats import atm, markerset
    from . import render
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    fig = atm.read(ASSETS / "human16.atm")
    ms = markerset.read(ASSETS / "cmu41.txt")
    capture, truth = synth.figure_capture(fig, ms, frames=args.frames, noise=0.001, seed=0)
    path = out / "demo_capture.c3d"
    c3d.write(path, capture)
    progress(f"wrote {path} ({capture.n_markers} markers x {capture.n_frames} frames, 1 mm noise)")
    ns = parser().parse_args(["run", str(path), "--bvh", str(out / "demo.bvh"),
                              "--motion", str(out / "demo_motion.txt"), "--data", str(out / "demo_angles.csv"),
                              "--calibration", "FIGURE"])
    solved = pipeline(ns)
    errors = synth.centre_errors(solved.solution, truth, fig)
    report = {"capture": str(path), "frames": capture.n_frames, "noise_m": 0.001,
              "joints": [{"name": j.name, "kind": j.kind, "solved": j.solved, "error_rms_m": errors.get(j.name),
                          "std_error_m": j.std_error} for j in solved.solution.joints],
              "mean_error_m": float(np.mean(list(errors.values()))), "worst_error_m": max(errors.values())}
    from ..core.formats.atomic import write_text
    from ..core.model.solution import plain
    write_text(out / "demo_report.json", json.dumps(plain(report), indent=1, allow_nan=False) + "\n")
    progress(f"solved vs true: mean {report['mean_error_m'] * 1000:.2f} mm, worst "
              f"{report['worst_error_m'] * 1000:.2f} mm -> {out / 'demo_report.json'}")
    if not args.no_render:
        picture = render.still(bpy.context, out / "demo.png", frame=bpy.context.scene.frame_start
                               + capture.n_frames // 2)
        progress(f"rendered {picture}")
    _save(out / "demo.blend", backup=False)


def main(argv):
    """Run the command line ``argv`` (list of str, without the program name); returns the exit
    code: 0 success, 2 bad input (the message names the file and place), 1 any other failure
    (with its traceback, for a bug report). Warnings go to stderr, and their count at the end."""
    from . import oprun
    oprun.WARNINGS.clear()
    try:
        args = parser().parse_args(list(argv))
        {"import": _import, "run": _run, "demo": _demo}[args.command](args)
    except CoreError as exc:
        print(f"rotation_points: error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return int(exc.code or 0)
    except Exception as exc:  # a bug: report it whole, exit 1
        import traceback
        detail = str(exc) if isinstance(exc, OperatorBug) else traceback.format_exc()
        print(f"rotation_points: failed (a bug; please report it):\n{detail}", file=sys.stderr)
        return 1
    finally:
        if oprun.WARNINGS:
            progress(f"{len(oprun.WARNINGS)} warning(s)")
    return 0


def register():
    global _handle
    _handle = bpy.utils.register_cli_command("rotation_points", main)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
