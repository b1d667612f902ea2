"""``python -m core <command>``: Rotation Points without Blender."""

import sys

from .cli import main

sys.exit(main(sys.argv[1:]))
