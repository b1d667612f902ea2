import numpy as np

from core.maths import rotations


def test_matrix_round_trip_and_sign_continuity():
    rng = np.random.default_rng(0)
    R = rotations.rotvec_to_matrix(rng.normal(size=(500, 3)) * 2)
    q = rotations.quaternions_from_matrices(R)
    assert np.allclose(np.linalg.norm(q, axis=1), 1)
    assert np.allclose(rotations.quaternions_to_matrices(q), R, atol=1e-12)
    assert np.allclose(rotations.quaternions_to_matrices(-3 * q), R, atol=1e-12)   # sign and scale free
    path = rotations.quaternions_from_matrices(rotations.rotvec_to_matrix(np.linspace(0, 6, 200)[:, None] * [0, 0, 1]))
    flipped = path * np.where(np.arange(200) % 3 == 0, -1, 1)[:, None]
    flipped[50] = np.nan
    smooth = rotations.continuous_quaternions(flipped)
    ok = np.isfinite(smooth).all(axis=1)
    assert np.isnan(smooth[50]).all()
    assert (np.einsum("ij,ij->i", smooth[ok][1:], smooth[ok][:-1]) > 0).all()


def test_turning_z_to():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(100, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[0] = [0, 0, -1]
    v[1] = [0, 0, 1]
    R = rotations.quaternions_to_matrices(rotations.quaternions_turning_z_to(v))
    assert np.allclose(R[:, :, 2], v, atol=1e-12)
