"""Lab axes of a capture (POINT:X_SCREEN / Y_SCREEN) to Blender's +Z-up frame."""

import numpy as np

from .errors import CoreError

_AXES = {"X": 0, "Y": 1, "Z": 2}


def axis_vector(text):
    """'+X', '-Z', 'y' ... -> (3,) unit vector."""
    text = str(text).strip().upper()
    sign = -1.0 if text.startswith("-") else 1.0
    letter = text.lstrip("+-")
    if letter not in _AXES:
        raise CoreError(f"an axis is '+X', '-X', '+Y', '-Y', '+Z' or '-Z', got {text!r}")
    vec = np.zeros(3)
    vec[_AXES[letter]] = sign
    return vec


def screen_matrix(x_screen="+X", y_screen="+Z"):
    """(3, 3) rotation R with ``blender = R @ lab``.

    The lab axis drawn to the right on screen (X_SCREEN) becomes Blender +X, the one drawn
    upward (Y_SCREEN) becomes +Z, and +Y completes a right-handed frame.
    """
    right, up = axis_vector(x_screen), axis_vector(y_screen)
    if abs(right @ up) > 0:
        raise CoreError(f"X_SCREEN {x_screen!r} and Y_SCREEN {y_screen!r} name the same axis")
    return np.stack([right, np.cross(up, right), up])


def capture_matrix(parameters):
    """(3, 3) matrix from a capture's POINT:X_SCREEN/Y_SCREEN, identity where they are absent.

    Returns ``(matrix, warning or None)``.
    """
    point = parameters.get("POINT", {})
    xs, ys = (v[0] if isinstance(v, tuple) and v else v
              for v in (point.get("X_SCREEN"), point.get("Y_SCREEN")))
    if xs is None and ys is None:
        return np.eye(3), None
    try:
        return screen_matrix(xs or "+X", ys or "+Z"), None
    except CoreError as exc:
        return np.eye(3), f"POINT:X_SCREEN/Y_SCREEN ignored: {exc}"
