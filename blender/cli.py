"""``blender --background --command rotation_points <subcommand> ...``

Subcommands: ``import`` (C3D files into the scene, optionally saved as .blend) and ``demo``
(the embedded default). Exit status 0 on success, 2 on bad input, 1 on any other failure.
"""

import argparse
import sys
from pathlib import Path

import bpy

from ..core import c3d, synth
from ..core.errors import CoreError
from . import markers
from .transaction import rollback

_handle = None


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise CoreError(f"{self.prog}: {message}")


def parser():
    p = _Parser(prog="blender --command rotation_points",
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
    imp.add_argument("--hide-invalid", action="store_true")
    imp.add_argument("--analog", action="store_true", help="import analog channels")
    imp.add_argument("--no-events", action="store_true")
    demo = sub.add_parser("demo", help="import a synthetic capture (the embedded default)")
    demo.add_argument("--out", default="out/demo", help="output folder")
    return p


def _progress(message):
    print(f"rotation_points: {message}", file=sys.stderr, flush=True)


def _save(path):
    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(path), check_existing=False)
    _progress(f"saved {path}")


def _import(args):
    context = bpy.context
    with rollback(context):
        collections, warnings = markers.load(
            context, files=[{"name": str(Path(p).resolve())} for p in args.captures],
            directory="", units=args.units, rate=args.rate, rate_scale=args.rate_scale,
            global_scale=args.scale, start_frame=args.start_frame,
            use_scene_rate=not args.keep_scene_rate, residual_limit=args.residual_limit,
            hide_invalid=args.hide_invalid, import_analog=args.analog,
            import_events=not args.no_events)
    for w in warnings:
        _progress(f"warning: {w}")
    for coll in collections:
        _progress(f"imported {coll.name}: {len(coll.objects)} markers")
    if args.out:
        _save(args.out)


def _demo(args):
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    capture, truth = synth.rotating_segment(frames=480, n_markers=4)
    path = out / "demo_capture.c3d"
    c3d.write(path, capture)
    _progress(f"wrote {path} ({capture.n_markers} markers x {capture.n_frames} frames, "
              f"true joint centre {truth['centre'].tolist()} m)")
    ns = parser().parse_args(["import", str(path), "--out", str(out / "demo.blend")])
    _import(ns)


def main(argv):
    """Run the command line ``argv`` (list of str, without the program name); returns the exit code."""
    try:
        args = parser().parse_args(list(argv))
        {"import": _import, "demo": _demo}[args.command](args)
    except CoreError as exc:
        print(f"rotation_points: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, RuntimeError) as exc:
        print(f"rotation_points: failed: {exc}", file=sys.stderr)
        return 1
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def register():
    global _handle
    _handle = bpy.utils.register_cli_command("rotation_points", main)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None
