"""Rotation Points core: formats, fitting and the hierarchy solver in pure numpy.

Never imports Blender. Importable as ``core`` with the repository root on ``sys.path``.
"""

# The names the README documents, where they lived before core/ was split by concern.
from .formats import atm, c3d, markerset  # noqa: E402,F401
from .maths import fit, skeleton  # noqa: E402,F401
