"""Command line of ``python -m core``. Exit status 0 on success, 2 on bad input."""

import argparse
import sys
from pathlib import Path

import numpy as np

from .errors import CoreError
from .files import ASSETS


class Parser(argparse.ArgumentParser):
    """argparse whose usage errors are CoreErrors (exit status 2, not SystemExit)."""

    def error(self, message):
        raise CoreError(f"{self.prog}: {message}")


MARKERSET_HELP = "marker set file, or a bundled set's name (default: the bundled set that fits the labels)"


def parser():
    """The ``python -m core`` argument parser.

    Parameters
    ----------
    None

    Returns
    -------
    argparse.ArgumentParser
    """
    p = Parser(prog="python -m core", description="Rotation Points core, without Blender.")
    sub = p.add_subparsers(dest="command", required=True)
    build = sub.add_parser("build-assets", help="regenerate the bundled human16 figure and cmu41 set")
    build.add_argument("--out", default=str(ASSETS), help="folder (default: the bundled assets/)")
    solve = sub.add_parser("solve", help="joint centres and axes of captures of one actor")
    solve.add_argument("captures", nargs="+", help="C3D files (takes of one actor pool)")
    _solve_args(solve)
    solve.add_argument("--json", help="write the joints here")
    solve.add_argument("--npz", help="write per-frame centres and segment frames here")
    batch = sub.add_parser("batch", help="solve a library of takes on Dask, one result and a summary row each")
    batch.add_argument("inputs", nargs="+", help="C3D files or folders (searched recursively for .c3d)")
    batch.add_argument("--out", required=True, help="folder of the results, summary.csv and summary.html")
    batch.add_argument("--workers", type=int, help="worker processes of the local cluster (default: one per core)")
    batch.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786) instead")
    batch.add_argument("--resume", action="store_true",
                       help="skip inputs whose results exist and are newer than the input")
    batch.add_argument("--npz", action="store_true", help="also write each result's per-frame .npz")
    batch.add_argument("--group", help="pool a subject's takes into one solve: 'folder' (the takes in one "
                                       "folder), or a regular expression whose match in the file name (its "
                                       "first group, if any) names the subject")
    _solve_args(batch)
    demo = sub.add_parser("demo", help="synthetic capture of the bundled figure, solved, errors")
    demo.add_argument("--out", help="folder for the capture, JSON and NPZ")
    demo.add_argument("--frames", type=int, default=2400)
    demo.add_argument("--seed", type=int, default=0)
    corr = sub.add_parser("correlate", help="write a correlation template for a capture")
    corr.add_argument("capture")
    corr.add_argument("--markerset", help=MARKERSET_HELP)
    corr.add_argument("--auto", action="store_true",
                      help="the segments found from the motion, written with the marker set beside it")
    corr.add_argument("--figure", default=str(ASSETS / "human16.atm"), help="the figure --auto lays them on")
    corr.add_argument("--static", action="append", default=[], metavar="STATIC.c3d",
                      help="with --auto: a static trial whose landmarks calibrate the segments found (repeatable)")
    corr.add_argument("-o", "--out", required=True)
    return p


def _solve_args(p):
    from .solving import SEGMENTS
    p.add_argument("--figure", default=str(ASSETS / "human16.atm"))
    p.add_argument("--markerset", help=MARKERSET_HELP)
    p.add_argument("--correlation", help="marker association file (default: match labels)")
    p.add_argument("--segments", choices=SEGMENTS, default="auto",
                   help="without --markerset or --correlation: a bundled set's labels ('labels'), the "
                        "segments found from the motion ('motion'), or the labels where a set names at "
                        "least 60%% of the markers and gives a plausible skeleton ('auto', the default)")
    p.add_argument("--frames", help="A:B frame indices of each take (Python slice)")


def progress(message):
    """A progress or warning line on stderr.

    Parameters
    ----------
    message : str

    Returns
    -------
    None
    """
    print(f"rotation_points: {message}", file=sys.stderr, flush=True)


def _options(args):
    from .solving import SolveOptions, parse_frames
    return SolveOptions(figure=args.figure, markerset=args.markerset, correlation=args.correlation,
                        frames=parse_frames(args.frames), segments=args.segments)


def _write_outputs(solution, args):
    """Write --json / --npz, except for a solution that is no result (nothing is written then, an
    older file at the path stays as it was)."""
    from . import solving
    if solving.unsolved(solution) is not None:
        for path in (args.json, args.npz):
            if path:
                progress(f"not written: {path}")
        return
    if args.json:
        solving.write_json(args.json, solution)
        progress(f"wrote {args.json}")
    if args.npz:
        solving.write_npz(args.npz, solution)
        progress(f"wrote {args.npz}")


def _print_joints(solution):
    progress(solution.matched)
    print(f"{'joint':16s} {'kind':8s} {'method':7s} {'rms mm':>8s} {'se mm':>7s} {'data %':>7s} "
          f"{'prior':20s} {'samples':>8s}  warnings")
    for j in solution.joints:
        share = f"{j.data_share * 100:7.0f}" if np.isfinite(j.data_share) else f"{'-':>7s}"
        print(f"{j.name:16s} {j.kind:8s} {j.method:7s} {j.rms * 1000:8.2f} {j.std_error * 1000:7.2f} {share} "
              f"{j.prior_source or '-':20s} {j.n:8d}  " + "; ".join(j.warnings))


def _solve(args):
    from . import solving
    options = _options(args)
    fig, ms, _ = inputs = solving.read_inputs(options)
    caps = solving.read_captures(args.captures, lambda warning: progress(f"warning: {warning}"))
    solution = solving.solve(caps, inputs, options, progress)
    if solution.found is not None:
        from .maths import discovery
        for line in discovery.lines(solution.found):
            progress(line)
    _print_joints(solution)
    _write_outputs(solution, args)
    return _status(solution)


def _status(solution):
    from .solving import unsolved
    for w in solution.warnings:
        progress(f"warning: {w}")
    why = unsolved(solution)
    if why:
        progress(f"error: {why}")
        return 2
    return 0


def _demo(args):
    import numpy as np

    from .formats import atm, c3d, markerset
    from .maths import skeleton
    from .synthetic import synth
    fig = atm.read(ASSETS / "human16.atm")
    ms = markerset.read(ASSETS / "cmu41.txt")
    progress(f"synthetic capture: {args.frames} frames of {fig.name} with {ms.name}, 1 mm noise")
    cap, truth = synth.figure_capture(fig, ms, frames=args.frames, seed=args.seed)
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        c3d.write(Path(args.out) / "demo_capture.c3d", cap)
        from .formats.atomic import atomic_open
        with atomic_open(Path(args.out) / "demo_truth.npz", "wb") as fh:
            np.savez(fh, segment_names=np.array([s.name for s in fig.segments]), centres=truth["centres"],
                     rotations=truth["rotations"], root_translation=truth["root_translation"])
    solution = skeleton.solve(cap, fig, ms, progress=progress)
    errors = synth.centre_errors(solution, truth, fig)
    print(f"{'joint':16s} {'kind':7s} {'error rms mm':>13s} {'std_error mm':>13s}")
    for j in solution.joints:
        error = f"{errors[j.name] * 1000:13.2f}" if j.name in errors else f"{'unsolved':>13s}"
        print(f"{j.name:16s} {j.kind:7s} {error} {j.std_error * 1000:13.2f}")
    print(f"mean {np.mean(list(errors.values())) * 1000:.2f} mm, worst {max(errors.values()) * 1000:.2f} mm")
    if args.out:
        args.json, args.npz = str(Path(args.out) / "solution.json"), str(Path(args.out) / "solution.npz")
        _write_outputs(solution, args)
    return _status(solution)


def _correlate(args):
    from .formats import c3d, correlation, markerset
    if args.static and not args.auto:
        raise CoreError("correlate: --static calibrates the segments found from the motion; it needs --auto")
    cap = c3d.read(args.capture)
    if args.auto:
        return _correlate_found(args, cap)
    ms = markerset.named(args.markerset) if args.markerset else markerset.detect(
        cap.labels, cap.point_kinds, source=args.capture, descriptions=cap.point_descriptions).markerset
    corr = correlation.template(cap.labels, ms, descriptions=cap.point_descriptions)
    correlation.write(args.out, corr)
    matched = sum(1 for _, right, _ in corr.pairs if right)
    progress(f"wrote {args.out}: {matched} of {len(cap.labels)} labels matched to {ms.name}")


def _correlate_found(args, cap):
    """``correlate --auto``: what the motion finds, as a correlation and the marker set it names
    (the part of the person a solve would lay: the lower body alone where it solves only that);
    with ``--static``, the landmarks those takes calibrate appended (their capture labels)."""
    from .formats import atm, c3d, correlation
    from .maths import skeleton, tracks
    if args.markerset:
        raise CoreError("correlate: --auto finds the segments from the motion; it takes no --markerset")
    statics = [c3d.read(path) for path in args.static]
    figure = atm.read(args.figure)
    part = skeleton.motion_part([cap, *statics], figure)
    found, labels, columns, notes = tracks.found_columns([cap, *statics], figure, part=part)
    _, ms_path = correlation.write_found(args.out, labels, columns, found.markerset, found.reasons())
    for line in [*found.lines(), *notes]:
        progress(line)
    progress(f"wrote {args.out} and {ms_path}: {len(columns)} of {len(labels)} labels on "
             f"{len(found.segments)} segments ({found.summary()})")


def _build_assets(args):
    from .synthetic import humanoid
    fig = humanoid.write_assets(args.out)
    print(f"wrote {fig.path} and {len(fig.segments)} meshes", file=sys.stderr)


def _batch(args):
    from .batch import run
    return run.main(args, _options(args))


COMMANDS = {"build-assets": _build_assets, "solve": _solve, "batch": _batch, "demo": _demo,
            "correlate": _correlate}


def _slices_joined(argv):
    """``--frames -600:`` as ``--frames=-600:``: argparse takes a value that starts with '-' and is
    not a number for an option."""
    out = []
    for arg in argv:
        if out and out[-1] == "--frames" and arg.startswith("-") and ":" in arg:
            out[-1] = f"--frames={arg}"
        else:
            out.append(arg)
    return out


def main(argv):
    """Run ``python -m core``.

    Parameters
    ----------
    argv : list of str or None
        Default: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 on success; 2 for bad input (the message names the file and place) and when no joint
        could be solved.
    """
    try:
        args = parser().parse_args(_slices_joined(list(argv)))
        return COMMANDS[args.command](args) or 0
    except CoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return int(exc.code or 0)
