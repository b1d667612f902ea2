"""Rotation matrices to quaternions (w, x, y, z), vectorised, with sign continuity."""

import numpy as np


def from_matrices(R):
    """(F, 3, 3) rotations -> (F, 4) unit quaternions w, x, y, z (Shepperd's method)."""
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


def to_matrices(q):
    """(F, 4) w, x, y, z quaternions, normalised here as Blender does -> (F, 3, 3) rotations."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def turning_z_to(v):
    """(F, 4) w, x, y, z quaternions of the shortest rotation taking +Z onto unit vectors v (F, 3)."""
    v = np.asarray(v, dtype=np.float64)
    q = np.column_stack([1.0 + v[:, 2], -v[:, 1], v[:, 0], np.zeros(len(v))])   # w, (z x v)
    q[q[:, 0] < 1e-9] = [0.0, 1.0, 0.0, 0.0]                                      # v = -Z: half turn
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def continuous(q):
    """Flip signs so consecutive quaternions (F, 4) stay on one hemisphere (NaN rows kept)."""
    q = np.array(q, dtype=np.float64)
    ok = np.isfinite(q).all(axis=1)
    qf = q[ok]
    if len(qf) > 1:
        dots = np.einsum("ij,ij->i", qf[1:], qf[:-1])
        signs = np.cumprod(np.concatenate([[1.0], np.where(dots < 0, -1.0, 1.0)]))
        q[ok] = qf * signs[:, None]
    return q
