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
    _figure_args(solve)
    solve.add_argument("--correlation", help="marker association file (default: match labels)")
    solve.add_argument("--segments", choices=("auto", "labels", "motion"), default="auto",
                       help="without --markerset or --correlation: a bundled set's labels ('labels'), the "
                            "segments found from the motion ('motion'), or the labels where a set names at "
                            "least 60%% of the markers and gives a plausible skeleton ('auto', the default)")
    solve.add_argument("--json", help="write the joints here")
    solve.add_argument("--npz", help="write per-frame centres and segment frames here")
    solve.add_argument("--frames", help="A:B frame indices of each take (Python slice)")
    demo = sub.add_parser("demo", help="synthetic capture of the bundled figure, solved, errors")
    demo.add_argument("--out", help="folder for the capture, JSON and NPZ")
    demo.add_argument("--frames", type=int, default=2400)
    demo.add_argument("--seed", type=int, default=0)
    corr = sub.add_parser("correlate", help="write a correlation template for a capture")
    corr.add_argument("capture")
    corr.add_argument("--markerset", help="marker set (default: the bundled set that fits the labels)")
    corr.add_argument("--auto", action="store_true",
                      help="the segments found from the motion, written with the marker set beside it")
    corr.add_argument("--figure", default=str(ASSETS / "human16.atm"), help="the figure --auto lays them on")
    corr.add_argument("-o", "--out", required=True)
    return p


def _figure_args(p):
    p.add_argument("--figure", default=str(ASSETS / "human16.atm"))
    p.add_argument("--markerset", help="marker set (default: the bundled set that fits the labels)")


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


def _frames(text):
    if not text:
        return None
    a, sep, b = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return (int(a) if a else None, int(b) if b else None)
    except ValueError:
        raise CoreError(f"--frames takes A:B frame indices, got {text!r}") from None


def _load(args):
    from .formats import atm, c3d, markerset
    fig = atm.read(args.figure)
    ms = markerset.read(args.markerset) if args.markerset else None
    if ms is not None:
        markerset.check_against(ms, fig)
    caps = [c3d.read(p) for p in args.captures]
    for cap in caps:
        for w in cap.warnings:
            progress(f"warning: {Path(cap.source).name}: {w}")
    return fig, ms, caps


def _write_outputs(solution, figure, args):
    import json

    import numpy as np

    from .formats.atomic import atomic_open, write_text
    if args.json:
        write_text(args.json, json.dumps(solution.as_dict(), indent=1, allow_nan=False) + "\n")
        progress(f"wrote {args.json}")
    if args.npz:
        take = solution.takes[0]
        with atomic_open(args.npz, "wb") as fh:
            np.savez(fh, joint_names=np.array(solution.joint_names), centres=take.centres,
                     segment_names=np.array(solution.segment_names), origins=take.origins,
                     axes=take.axes)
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
    from .formats import correlation, markerset
    from .maths import skeleton
    fig, ms, caps = _load(args)
    corr = correlation.read(args.correlation) if args.correlation else None
    if corr is not None and ms is None:
        own = "" if (ASSETS / corr.markerset).is_file() else Path(args.correlation).parent   # bundled first
        ms = markerset.read(correlation.markerset_path(corr, own))
    solution = skeleton.solve(caps, fig, ms, corr, frames=_frames(args.frames), progress=progress,
                              segments=args.segments)
    if solution.found is not None:
        from .maths import discovery
        for line in discovery.lines(solution.found):
            progress(line)
    _print_joints(solution)
    _write_outputs(solution, fig, args)
    return _status(solution)


def _status(solution):
    solvable = [j for j in solution.joints if j.kind != "fixed"]
    for w in solution.warnings:
        progress(f"warning: {w}")
    if solvable and not any(j.solved for j in solvable):
        progress("error: no joint could be solved")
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
        _write_outputs(solution, fig, args)
    return _status(solution)


def _correlate(args):
    from .formats import c3d, correlation, markerset
    cap = c3d.read(args.capture)
    if args.auto:
        return _correlate_found(args, cap)
    ms = markerset.read(args.markerset) if args.markerset else markerset.detect(
        cap.labels, cap.point_kinds, source=args.capture, descriptions=cap.point_descriptions).markerset
    corr = correlation.template(cap.labels, ms, descriptions=cap.point_descriptions)
    correlation.write(args.out, corr)
    matched = sum(1 for _, right, _ in corr.pairs if right)
    progress(f"wrote {args.out}: {matched} of {len(cap.labels)} labels matched to {ms.name}")


def _correlate_found(args, cap):
    """``correlate --auto``: what the motion finds, as a correlation and the marker set it names."""
    from .formats import atm, correlation
    from .maths import discovery
    if args.markerset:
        raise CoreError("correlate: --auto finds the segments from the motion; it takes no --markerset")
    found = discovery.discover(cap, atm.read(args.figure))
    _, ms_path = correlation.write_found(args.out, cap.labels, found.columns, found.markerset, found.reasons())
    for line in found.lines():
        progress(line)
    progress(f"wrote {args.out} and {ms_path}: {len(found.columns)} of {len(cap.labels)} labels on "
             f"{len(found.segments)} segments ({found.summary()})")


def _build_assets(args):
    from .synthetic import humanoid
    fig = humanoid.write_assets(args.out)
    print(f"wrote {fig.path} and {len(fig.segments)} meshes", file=sys.stderr)


COMMANDS = {"build-assets": _build_assets, "solve": _solve, "demo": _demo, "correlate": _correlate}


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
        args = parser().parse_args(list(argv))
        return COMMANDS[args.command](args) or 0
    except CoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return int(exc.code or 0)
