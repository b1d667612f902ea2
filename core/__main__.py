"""``python -m core <command>``: Rotation Points without Blender."""

import sys

from .cli import main

if __name__ == "__main__":   # a Dask worker process imports this module as __mp_main__
    sys.exit(main(sys.argv[1:]))
