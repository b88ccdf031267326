"""Feature vectors [lambda * c'(v), p(v)] and their PCA (core/features.py, Eq. 6-8)."""

import numpy as np

from pcaseg_addon.core.features import feature_vectors, normalise_coordinates, pca, principal_frame

RNG = np.random.default_rng(7)


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_coordinates_map_to_the_unit_box_and_a_flat_axis_to_zero():
    points = np.column_stack([RNG.uniform(-3, 5, 50), RNG.uniform(10, 11, 50), np.full(50, 2.0)])
    out = normalise_coordinates(points)
    np.testing.assert_allclose(out.min(0), [0, 0, 0])
    np.testing.assert_allclose(out.max(0), [1, 1, 0])


def test_feature_vectors_weigh_positions_by_lambda_and_end_with_protrusion():
    centroid = RNG.normal(size=(40, 3))
    p = RNG.uniform(size=40)
    x = feature_vectors(centroid, p, 0.25)
    assert x.shape == (40, 4)
    np.testing.assert_array_equal(x[:, 3], p)
    np.testing.assert_allclose(x[:, :3].max(0), 0.25)


def test_principal_frame_does_not_depend_on_the_mesh_orientation():
    points = RNG.normal(size=(200, 3)) * [5.0, 2.0, 0.5]
    area = RNG.uniform(0.5, 1.5, 200)
    a = principal_frame(points, area)
    b = principal_frame(points @ _rotation(3).T + [4, -2, 9], area)
    np.testing.assert_allclose(np.abs(a), np.abs(b), atol=1e-9)  # each axis up to its sign
    assert np.all(np.diff(a.var(0)) < 0)  # largest spread first


def test_pca_orders_the_variance_and_points_protrusion_up_the_first_axis():
    x = np.column_stack([RNG.normal(size=300) * 0.1, RNG.normal(size=(300, 2)) * 0.05,
                         RNG.uniform(size=300)])
    for sign in (1, -1):
        proj, ratio, axes = pca(x * [1, 1, 1, sign])
        assert np.all(np.diff(ratio) <= 0) and abs(ratio.sum() - 1) < 1e-12
        assert axes[3, 0] > 0  # protrusion loads positively on PC1, whatever its sign
        np.testing.assert_allclose(proj.mean(0), 0.0, atol=1e-12)
        np.testing.assert_allclose(np.abs(axes.T @ axes), np.eye(4), atol=1e-12)


def test_pca_of_constant_features_has_zero_variance_ratios():
    proj, ratio, _ = pca(np.ones((10, 4)))
    np.testing.assert_array_equal(ratio, np.zeros(4))
    np.testing.assert_allclose(proj, 0.0)
