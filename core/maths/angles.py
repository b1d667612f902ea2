"""Joint angles from a :class:`core.maths.skeleton.Solution` (docs/METHOD.md section 8), in degrees.

Each segment's rotation from rest is ``Q_s(t) = A_s(t) B_s^T`` (B_s: its marker frame at the
figure's rest pose; where unknown, its frame at the reference frame t0). A joint's local
rotation ``Q_parent^T Q_s`` is split into the figure's rotational DOFs (core.maths.kinematics).
"""

import numpy as np

from .rotations import decompose


def segment_rotations(solution, take=0, reference="figure"):
    """Every segment's rotation from rest over one take.

    Parameters
    ----------
    solution : Solution
    take : int
    reference : {'figure', 'frame'}
        'figure': from the figure's rest pose (where the marker set gives positions); 'frame':
        from the pose at the solution's reference frame.

    Returns
    -------
    (F, S, 3, 3) ndarray
        NaN where a segment's marker frame is missing.

    Raises
    ------
    ValueError
        For another reference.
    """
    A = solution.takes[take].axes
    t0 = min(solution.reference_frame, len(A) - 1)
    if reference == "figure":
        B = np.where(np.isfinite(solution.rest_axes), solution.rest_axes, A[t0])
    elif reference == "frame":
        B = A[t0]
    else:
        raise ValueError(f"reference must be 'figure' or 'frame', got {reference!r}")
    return np.einsum("fsij,skj->fsik", A, B)


def local_rotations(solution, figure, take=0, reference="figure"):
    """Every segment's rotation relative to its parent (the root's: to the world).

    Parameters
    ----------
    solution : Solution
    figure : Figure
    take : int
    reference : {'figure', 'frame'}
        As for :func:`segment_rotations`.

    Returns
    -------
    dict
        {segment index: (F, 3, 3) ndarray}.
    """
    Q = segment_rotations(solution, take, reference)
    out = {}
    for seg in figure.segments:
        q = Q[:, seg.index]
        out[seg.index] = q if seg.parent is None else np.einsum("fji,fjk->fik", Q[:, seg.parent], q)
    return out


def joint_angles(solution, figure, take=0, reference="figure"):
    """Joint angles about the figure's rotational freedoms.

    Parameters
    ----------
    solution : Solution
    figure : Figure
    take : int
    reference : {'figure', 'frame'}
        As for :func:`segment_rotations`.

    Returns
    -------
    dict
        {segment name: (F, k) ndarray of degrees about its k freedoms, in file order}, NaN where
        a frame is missing.
    """
    local = local_rotations(solution, figure, take, reference)
    angles = {}
    for seg in figure.segments:
        if seg.joint is None or not seg.joint.rotations:
            continue
        R = local[seg.index]
        ok = np.isfinite(R).all(axis=(1, 2))
        values = np.full((len(R), len(seg.joint.rotations)), np.nan)
        if ok.any():
            axes = np.stack([d.axis for d in seg.joint.rotations])
            values[ok] = np.degrees(decompose(R[ok], axes))
        angles[seg.name] = values
    return angles


def columns(figure):
    """Column names of a joint-angle table.

    Parameters
    ----------
    figure : Figure

    Returns
    -------
    list of str
        'Segment:k' per rotational freedom, in figure order.
    """
    return [f"{seg.name}:{k}" for seg in figure.segments if seg.joint is not None
            for k in range(len(seg.joint.rotations))]


def table(angles, figure):
    """A joint-angle table.

    Parameters
    ----------
    angles : dict
        From :func:`joint_angles`.
    figure : Figure

    Returns
    -------
    (F, C) ndarray
        Degrees, in :func:`columns` order.
    """
    cols = [angles[seg.name][:, k] for seg in figure.segments if seg.joint is not None
            for k in range(len(seg.joint.rotations))]
    return np.stack(cols, axis=1) if cols else np.zeros((0, 0))
