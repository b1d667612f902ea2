"""Rotation Points core: formats, fitting and the hierarchy solver in pure numpy.

Never imports Blender. Importable as ``core`` with the repository root on ``sys.path``.
"""
