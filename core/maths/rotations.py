"""Rotations in numpy, vectorised over leading axes: axis-angle vectors, rotations about an
axis, the split of a rotation into successive turns about given axes (a figure's freedoms,
Blender's Euler orders), and unit quaternions (w, x, y, z) with sign continuity."""


import numpy as np

from ..errors import CoreError

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def rotvec_to_matrix(rotvec):
    """Rotation matrices of axis-angle vectors (Rodrigues).

    Parameters
    ----------
    rotvec : (..., 3) array_like
        Axis times angle, radians.

    Returns
    -------
    (..., 3, 3) ndarray

    Examples
    --------
    >>> np.round(rotvec_to_matrix([0, 0, np.pi / 2]), 12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    rotvec = np.asarray(rotvec, dtype=np.float64)
    angle = np.linalg.norm(rotvec, axis=-1)[..., None, None]
    safe = np.where(angle > 0, angle, 1.0)
    k = rotvec / safe[..., 0]
    kx, ky, kz = k[..., 0], k[..., 1], k[..., 2]
    zero = np.zeros_like(kx)
    K = np.stack([np.stack([zero, -kz, ky], -1),
                  np.stack([kz, zero, -kx], -1),
                  np.stack([-ky, kx, zero], -1)], -2)
    eye = np.broadcast_to(np.eye(3), K.shape)
    return eye + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def axis_rotation(axis, angles):
    """Rotations about one axis.

    Parameters
    ----------
    axis : (3,) array_like
        Unit axis.
    angles : (F,) array_like
        Radians.

    Returns
    -------
    (F, 3, 3) ndarray
    """
    return rotvec_to_matrix(np.asarray(angles)[:, None] * np.asarray(axis)[None, :])


def vee(M):
    """The axial vector of a matrix's skew part, (M - M^T) / 2.

    Parameters
    ----------
    M : (..., 3, 3) array_like

    Returns
    -------
    (..., 3) ndarray
    """
    return 0.5 * np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                           M[..., 1, 0] - M[..., 0, 1]], axis=-1)


def angle_about(R, axis):
    """The angle of rotations about an axis (exact for pure rotations about it).

    Parameters
    ----------
    R : (F, 3, 3) array_like
    axis : (3,) array_like
        Unit axis.

    Returns
    -------
    (F,) ndarray
        Radians in (-pi, pi].
    """
    a = np.asarray(axis, dtype=np.float64)
    s = vee(R) @ a
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - np.einsum("i,...ij,j->...", a, R, a))
    return np.arctan2(s, c)


def decompose(R, axes):
    """Sequential angles with ``R = R(a1, t1) R(a2, t2) [R(a3, t3)]``: a rotation split into a
    figure's freedoms.

    Parameters
    ----------
    R : (F, 3, 3) array_like
    axes : (k, 3) array_like
        Unit freedom axes in order, k = 1, 2 or 3, mutually orthogonal for k > 1. For k = 2 the
        third angle (about a1 x a2), which the two freedoms cannot express, is dropped.

    Returns
    -------
    (F, k) ndarray
        Radians.

    Examples
    --------
    >>> R = axis_rotation([1, 0, 0], [0.3]) @ axis_rotation([0, 1, 0], [-0.2])
    >>> np.round(decompose(R, np.eye(3)[:2]), 12).tolist()
    [[0.3, -0.2]]
    """
    axes = np.asarray(axes, dtype=np.float64)
    k = len(axes)
    if k == 1:
        return angle_about(R, axes[0])[:, None]
    a1, a2 = axes[0], axes[1]
    a3 = axes[2] if k == 3 else np.cross(a1, a2)
    flip = np.linalg.det(np.stack([a1, a2, a3])) < 0
    if flip:
        a3 = -a3
    B = np.stack([a1, a2, a3], axis=1)            # columns: the DOF axes
    Rp = np.einsum("ji,fjk,kl->fil", B, R, B)     # B^T R B: intrinsic X-Y-Z about e1, e2, e3
    t2 = np.arcsin(np.clip(Rp[:, 0, 2], -1.0, 1.0))
    t1 = np.arctan2(-Rp[:, 1, 2], Rp[:, 2, 2])
    t3 = np.arctan2(-Rp[:, 0, 1], Rp[:, 0, 0])
    if flip:
        t3 = -t3
    out = np.stack([t1, t2, t3], axis=1)
    return out[:, :k]


def euler(R, order):
    """Euler angles of rotations in one of Blender's orders.

    Parameters
    ----------
    R : (F, 3, 3) array_like
    order : str
        One of :data:`EULER_ORDERS`; ``order[0]`` is applied first ('XYZ' means R = Rz Ry Rx).

    Returns
    -------
    (F, 3) ndarray
        Radians per local axis X, Y, Z.

    Raises
    ------
    CoreError
        For an order that is not one of :data:`EULER_ORDERS`.
    """
    if order not in EULER_ORDERS:
        raise CoreError(f"rotation order must be one of {', '.join(EULER_ORDERS)}, got {order!r}")
    index = ["XYZ".index(c) for c in reversed(order)]
    values = decompose(R, np.eye(3)[index])
    out = np.empty_like(values)
    out[:, index] = values
    return out


def euler_matrices(values, order):
    """Rotations of Euler angles (the inverse of :func:`euler`).

    Parameters
    ----------
    values : (F, 3) array_like
        Radians per local axis X, Y, Z.
    order : str
        One of :data:`EULER_ORDERS`.

    Returns
    -------
    (F, 3, 3) ndarray
    """
    out = np.broadcast_to(np.eye(3), (len(values), 3, 3)).copy()
    for c in order:
        i = "XYZ".index(c)
        out = axis_rotation(np.eye(3)[i], values[:, i]) @ out
    return out


def quaternions_from_matrices(R):
    """Unit quaternions of rotation matrices (Shepperd's method).

    Parameters
    ----------
    R : (F, 3, 3) array_like

    Returns
    -------
    (F, 4) ndarray
        w, x, y, z.
    """
    R = np.asarray(R, dtype=np.float64)
    tr = np.trace(R, axis1=1, axis2=2)
    q = np.empty((len(R), 4))
    diag = np.stack([R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], axis=1)
    choice = np.argmax(np.column_stack([tr, diag]), axis=1)
    for c in range(4):
        m = choice == c
        if not m.any():
            continue
        r = R[m]
        if c == 0:
            s = 2 * np.sqrt(1 + tr[m])
            q[m] = np.column_stack([s / 4, (r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                                    (r[:, 1, 0] - r[:, 0, 1]) / s])
        else:
            i = c - 1
            j, k = (i + 1) % 3, (i + 2) % 3
            s = 2 * np.sqrt(1 + r[:, i, i] - r[:, j, j] - r[:, k, k])
            out = np.empty((m.sum(), 4))
            out[:, 0] = (r[:, k, j] - r[:, j, k]) / s
            out[:, 1 + i] = s / 4
            out[:, 1 + j] = (r[:, j, i] + r[:, i, j]) / s
            out[:, 1 + k] = (r[:, k, i] + r[:, i, k]) / s
            q[m] = out
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def quaternions_to_matrices(q):
    """Rotation matrices of quaternions, normalised here as Blender does.

    Parameters
    ----------
    q : (F, 4) array_like
        w, x, y, z, any length.

    Returns
    -------
    (F, 3, 3) ndarray
    """
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def quaternions_turning_z_to(v):
    """Quaternions of the shortest rotations taking +Z onto unit vectors.

    Parameters
    ----------
    v : (F, 3) array_like
        Unit vectors.

    Returns
    -------
    (F, 4) ndarray
        w, x, y, z (a half turn about X for v = -Z).
    """
    v = np.asarray(v, dtype=np.float64)
    q = np.column_stack([1.0 + v[:, 2], -v[:, 1], v[:, 0], np.zeros(len(v))])   # w, (z x v)
    q[q[:, 0] < 1e-9] = [0.0, 1.0, 0.0, 0.0]                                      # v = -Z: half turn
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def continuous_quaternions(q):
    """Quaternions with signs flipped so consecutive ones stay on one hemisphere.

    Parameters
    ----------
    q : (F, 4) array_like
        w, x, y, z; NaN rows are kept and skipped.

    Returns
    -------
    (F, 4) ndarray
    """
    q = np.array(q, dtype=np.float64)
    ok = np.isfinite(q).all(axis=1)
    qf = q[ok]
    if len(qf) > 1:
        dots = np.einsum("ij,ij->i", qf[1:], qf[:-1])
        signs = np.cumprod(np.concatenate([[1.0], np.where(dots < 0, -1.0, 1.0)]))
        q[ok] = qf * signs[:, None]
    return q
