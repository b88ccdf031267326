"""Umbrella-operator smoothing (core/smoothing.py, paper Eq. 1-2) on small meshes."""

import numpy as np
import pytest

from pcaseg_addon.core.mesh import prepare_mesh
from pcaseg_addon.core.smoothing import smooth_vertices, umbrella_operator

# A regular tetrahedron centred at the origin: every vertex neighbours the other three.
TETRA_V = np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)], np.float64)
TETRA_F = np.array([(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)])


def _mesh(vertices=TETRA_V, faces=TETRA_F):
    return prepare_mesh(vertices, faces)[0]


def test_umbrella_operator_averages_the_neighbours():
    mesh = _mesh()
    v = mesh.vertices
    w = umbrella_operator(mesh)
    np.testing.assert_allclose(np.asarray(w.sum(axis=1)).ravel(), 1.0)
    np.testing.assert_allclose(w @ v, -v / 3)  # the mean of the other three
    assert w.diagonal().max() == 0


def test_one_full_step_moves_each_vertex_to_its_neighbours_mean():
    mesh = _mesh()
    v = mesh.vertices
    np.testing.assert_allclose(smooth_vertices(mesh, 1.0, 1), -v / 3)
    np.testing.assert_allclose(smooth_vertices(mesh, 0.5, 1), 0.5 * v + 0.5 * (-v / 3))


def test_smoothing_shrinks_towards_the_centre_and_keeps_it():
    out = smooth_vertices(_mesh(), 0.5, 10)
    np.testing.assert_allclose(out.mean(0), 0.0, atol=1e-12)
    assert np.linalg.norm(out, axis=1).max() < np.linalg.norm(TETRA_V, axis=1).min()


def test_no_smoothing_returns_a_copy_and_the_input_is_never_modified():
    mesh = _mesh()
    before = mesh.vertices.copy()
    for delta, iterations in ((0.0, 10), (0.5, 0)):
        out = smooth_vertices(mesh, delta, iterations)
        np.testing.assert_array_equal(out, before)
        assert out is not mesh.vertices
    smooth_vertices(mesh, 0.5, 5)
    np.testing.assert_array_equal(mesh.vertices, before)


def test_progress_is_reported_after_every_iteration():
    """Every iteration: with thousands of them the bar still moves (issue 18); and once
    or more before the first, while the operator is built (signs of life on a big mesh)."""
    seen = []
    smooth_vertices(_mesh(), 0.5, 45, progress=seen.append)
    before = seen.index(1 / 45)
    assert before >= 1 and set(seen[:before]) == {0.0}
    assert seen[before:] == [(i + 1) / 45 for i in range(45)]


@pytest.mark.parametrize("ticking", [False, True])
def test_the_umbrella_operator_is_csr_matrix_s_own(ticking, monkeypatch):
    # Built in linear passes from the sorted edges: the arrays of the obvious build (with
    # a tick: its shares filled in blocks of rows, here small ones).
    import scipy.sparse as sp

    from pcaseg_addon.core import cores, smoothing

    from bench.creatures import make_creature
    from pcaseg_addon.core.mesh import unique_edges

    c = make_creature(n_limbs=3, seed=1, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    edges = unique_edges(mesh)
    n = len(mesh.vertices)
    rows, cols = np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]]
    degree = np.bincount(rows, minlength=n).astype(np.float64)
    expected = sp.csr_matrix((1.0 / degree[rows], (rows, cols)), shape=(n, n))
    ticks = []
    if ticking:
        monkeypatch.setattr(cores, "SLICE_ROWS", 37)
        monkeypatch.setattr(smoothing, "SLICE_ROWS", 37)
    got = umbrella_operator(mesh, (lambda: ticks.append(1)) if ticking else None)
    assert len(ticks) > n // 37 if ticking else not ticks
    assert got.indices.dtype == expected.indices.dtype
    assert np.array_equal(got.indptr, expected.indptr)
    assert np.array_equal(got.indices, expected.indices)
    assert np.array_equal(got.data, expected.data)


@pytest.mark.parametrize("pieces", [1, 2])
def test_renumbering_for_the_products_gives_the_same_bits(pieces, monkeypatch):
    """Large meshes of one piece are smoothed with their vertices renumbered for locality
    (breadth first): each row's entries keep their order, so every sum and the result are
    the same, bit for bit; a mesh of several pieces is smoothed as numbered."""
    from test_robustness import icosphere

    from pcaseg_addon.core import smoothing

    sphere, triangles = icosphere(4)
    sphere = sphere * (1.0 + 0.3 * np.sin(5 * sphere[:, :1]))  # not a sphere any more
    vertices, faces = sphere, np.asarray(triangles)
    if pieces == 2:  # a second copy beside the first
        vertices = np.vstack([vertices, vertices + (10.0, 0.0, 0.0)])
        faces = np.vstack([faces, faces + len(sphere)])
    mesh = _mesh(vertices, faces)
    as_numbered = smooth_vertices(mesh, 0.5, 40)
    monkeypatch.setattr(smoothing, "LOCAL_ORDER_VERTICES", 0)
    seen = []
    renumbered = smooth_vertices(mesh, 0.5, 40, progress=seen.append)
    assert np.array_equal(renumbered, as_numbered)
    assert seen[-1] == 1.0
    order = smoothing._local_order(umbrella_operator(mesh), 40)
    if pieces == 2:
        assert order is None
        return
    assert sorted(order.tolist()) == list(range(len(mesh.vertices)))
    assert not np.array_equal(order, np.arange(len(order)))
    # Too few products to pay for it: as numbered.
    assert smoothing._local_order(umbrella_operator(mesh), 10) is None
