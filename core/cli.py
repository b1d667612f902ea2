"""Command line of ``python -m core``. Exit status 0 on success, 2 on bad input."""

import argparse
import sys
from pathlib import Path

from .errors import CoreError

ASSETS = Path(__file__).resolve().parents[1] / "assets"


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise CoreError(f"{self.prog}: {message}")


def parser():
    p = _Parser(prog="python -m core", description="Rotation Points core, without Blender.")
    sub = p.add_subparsers(dest="command", required=True)
    build = sub.add_parser("build-assets", help="regenerate the bundled human16 figure and cmu41 set")
    build.add_argument("--out", default=str(ASSETS), help="folder (default: the bundled assets/)")
    return p


def _build_assets(args):
    from . import humanoid
    fig = humanoid.write_assets(args.out)
    print(f"wrote {fig.path} and {len(fig.segments)} meshes", file=sys.stderr)


COMMANDS = {"build-assets": _build_assets}


def main(argv):
    try:
        args = parser().parse_args(list(argv))
        COMMANDS[args.command](args)
    except CoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0
