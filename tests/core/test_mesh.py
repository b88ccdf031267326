"""Mesh input checks, welding and face geometry (core/mesh.py)."""

import numpy as np
import pytest

from pcaseg_addon.core.mesh import MeshError, face_geometry, flatten_faces, prepare_mesh

SQUARE = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], np.float64)


def test_the_three_face_forms_flatten_alike():
    tri = np.array([(0, 1, 2), (0, 2, 3)])
    for faces, sizes in ((tri, None), ([[0, 1, 2], [0, 2, 3]], None), (tri.ravel(), [3, 3])):
        cv, start = flatten_faces(faces, sizes)
        np.testing.assert_array_equal(cv, tri.ravel())
        np.testing.assert_array_equal(start, [0, 3, 6])
    with pytest.raises(MeshError, match="do not add up"):
        flatten_faces([0, 1, 2], [4])


def test_coincident_vertices_are_welded_and_degenerate_faces_marked():
    vertices = np.vstack([SQUARE, SQUARE[2]])  # vertex 4 repeats vertex 2
    mesh, valid = prepare_mesh(vertices, [[0, 1, 2], [0, 4, 3], [1, 2, 4]])
    assert len(mesh.vertices) == 4 and mesh.n_faces == 2
    np.testing.assert_array_equal(valid, [True, True, False])
    assert any("welded" in m for m in mesh.messages) and any("fewer than 3" in m for m in mesh.messages)


def test_face_geometry_of_a_quad_and_its_triangles():
    quad, _ = prepare_mesh(SQUARE, [[0, 1, 2, 3]])
    area, centroid, normal = face_geometry(quad)
    np.testing.assert_allclose(area, [1.0])
    np.testing.assert_allclose(centroid, [(0.5, 0.5, 0)])
    np.testing.assert_allclose(normal, [(0, 0, 1)])
    tris, _ = prepare_mesh(SQUARE, [[0, 1, 2], [0, 2, 3]])
    area, _, normal = face_geometry(tris)
    np.testing.assert_allclose(area, [0.5, 0.5])
    np.testing.assert_allclose(normal, [(0, 0, 1), (0, 0, 1)])


def test_the_canonical_rotation_in_chunks_is_the_same(monkeypatch):
    from pcaseg_addon.core import mesh as mesh_module

    rng = np.random.default_rng(5)
    corners = rng.integers(0, 50, 3 * 11)
    start = np.arange(0, 3 * 11 + 1, 3)
    whole = mesh_module.canonical_rotation(corners, start)
    monkeypatch.setattr(mesh_module, "ROTATION_CHUNK", 4)
    ticks = []
    chunked = mesh_module.canonical_rotation(corners, start, lambda: ticks.append(1))
    # One tick each side of the faces' size check, then one per chunk of 4 of the 11 faces.
    assert np.array_equal(whole, chunked) and len(ticks) == 2 + 3


def test_lexicographic_order_is_lexsorts():
    from pcaseg_addon.core.mesh import lexicographic_order

    rng = np.random.default_rng(3)
    for trial in range(200):
        n, k = int(rng.integers(0, 300)), int(rng.integers(1, 4))
        points = (rng.integers(-2, 3, (n, k)).astype(float) if trial % 3 else rng.random((n, k)))
        if trial % 5 == 0 and n:
            points[rng.integers(0, n, n // 3)] = -0.0  # equal to 0.0
        if trial % 7 == 0 and n:
            points[: n // 3, 0] = 1.0  # a third tied in the first column
        assert np.array_equal(lexicographic_order(points), np.lexsort(points.T[::-1]))
