"""SFM 3DMM of HeadFusion (thesis §3.5.1, eq. 3.5-3.6, 3.9): bases, Laplacian cache, symmetry, landmarks."""

from __future__ import annotations

import numpy as np
import pytest

from nodgaze.core.errors import DataError
from nodgaze.headpose.facemodel import graph_laplacian, laplacian_eigenbasis, load_face_model


@pytest.fixture(scope="module")
def fm(shared_dir):
    return load_face_model(shared_dir)


def test_shapes_and_scaled_orthonormal_bases(fm):
    N = 3448
    assert fm.mean.shape == (N, 3) and fm.triangles.shape == (6736, 3)
    assert fm.shape_basis.shape == (N, 3, 50) and fm.laplacian_basis.shape == (N, 50)
    assert fm.expression_basis.shape == (N, 3, 6) and fm.expression_names[0] == "anger"
    # orthonormal PCA basis x sqrt(eigenvalue): B^T B = diag(sigma^2)
    B = fm.shape_basis.reshape(3 * N, 50)
    np.testing.assert_allclose(B.T @ B, np.diag(fm.shape_sigma**2), rtol=1e-4, atol=1e-3 * fm.shape_sigma[0] ** 2)
    # Laplacian bases: orthogonal, beta = 1 moves vertices by 1 mm RMS
    L = fm.laplacian_basis
    np.testing.assert_allclose(L.T @ L / N, np.eye(50), atol=1e-6)
    # mean shape extent from facemodel/README.md
    assert fm.mean[:, 0].min() == pytest.approx(-74, abs=3) and fm.mean[:, 1].max() == pytest.approx(105, abs=3)


def test_laplacian_eigenvectors_and_cache(fm, tmp_path):
    Lap = graph_laplacian(fm.triangles, fm.n_vertices)
    vecs, vals = laplacian_eigenbasis(fm.triangles, fm.n_vertices, 10, tmp_path)
    (entry,) = list((tmp_path / "sfm_laplacian").iterdir())
    assert (entry / "basis.npz").is_file() and (entry / "manifest.json").is_file()
    # eigen-equation, ascending non-zero eigenvalues (the constant vector is left out)
    np.testing.assert_allclose(Lap @ vecs, vecs * vals, atol=1e-8)
    assert np.all(vals > 1e-6) and np.all(np.diff(vals) >= 0)
    vecs2, vals2 = laplacian_eigenbasis(fm.triangles, fm.n_vertices, 10, tmp_path)  # from the cache
    np.testing.assert_array_equal(vecs, vecs2)
    np.savez(entry / "basis.npz", vectors=vecs2 * 0, values=vals2)  # a damaged entry is not served
    vecs3, _ = laplacian_eigenbasis(fm.triangles, fm.n_vertices, 10, tmp_path)
    np.testing.assert_array_equal(vecs, vecs3)
    # the model's own first 10 bases are these eigenvectors
    np.testing.assert_allclose(np.abs(fm.laplacian_basis[:, :10] / np.sqrt(fm.n_vertices)), np.abs(vecs), atol=1e-6)


def test_shape_is_linear_in_the_coefficients(fm):
    a = np.zeros(50)
    a[0] = 1.0
    d = fm.shape(alpha=a) - fm.mean
    assert np.sqrt(np.mean(np.sum(d**2, 1))) == pytest.approx(fm.shape_sigma[0] / np.sqrt(fm.n_vertices), rel=1e-6)
    beta = np.zeros((50, 3))
    beta[3, 1] = 2.0
    d = fm.shape(beta=beta) - fm.mean
    assert np.allclose(d[:, [0, 2]], 0) and np.sqrt(np.mean(d[:, 1] ** 2)) == pytest.approx(2.0)
    np.testing.assert_allclose(fm.shape(delta=[0, 0, 0, 1.0, 0, 0]) - fm.mean, fm.expression_basis[:, :, 3])


def test_symmetry_map(fm):
    mirrored = fm.mean * np.array([-1.0, 1.0, 1.0])
    err = np.linalg.norm(mirrored - fm.mean[fm.symmetry], axis=1)
    assert np.median(err) < 1.0 and err.max() < 5.0
    assert np.mean(fm.symmetry[fm.symmetry] == np.arange(fm.n_vertices)) > 0.95
    assert fm.symmetry[0] == 444  # first line of sfm_reference_symmetry.txt: 445 (1-based)


def test_landmarks_normals_subset(fm):
    assert len(fm.landmark_ibug) == 50 and 30 in fm.landmark_ibug  # nose tip = iBUG 31
    nose = fm.landmark_vertices[list(fm.landmark_ibug).index(30)]
    assert fm.mean[nose, 2] > fm.mean[:, 2].max() - 5.0
    assert fm.normals()[nose, 2] > 0.9  # outward normals: +z at the nose tip
    lm = fm.landmarks_68(fm.mean)
    assert lm.shape == (68, 3) and np.isnan(lm[0]).all() and np.isfinite(lm[30]).all()
    s = fm.subset
    assert len(s) == 1000 and len(np.unique(s)) == 1000
    y_nose = fm.mean[fm.landmark_vertices[list(fm.landmark_ibug).index(33)], 1]
    upper = fm.mean[:, 1] > y_nose
    # denser on the rigid upper face than on the mouth/jaw
    assert np.mean(upper[s]) / np.mean(upper) > 1.1


def test_missing_files_name_the_path(tmp_path):
    with pytest.raises(DataError, match="sfm_shape_3448.bin"):
        load_face_model(tmp_path)
