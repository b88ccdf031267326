"""The dual graph: faces joined across shared edges, weights, orientation (core/dual_graph.py)."""

import numpy as np
import pytest

from pcaseg_addon.core.dual_graph import build_dual_graph, orient_normals
from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

TETRA_V = np.array([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)], np.float64)
TETRA_F = np.array([(0, 1, 2), (0, 3, 1), (0, 2, 3), (1, 3, 2)])


def _graph(faces):
    mesh, _ = prepare_mesh(TETRA_V, faces)
    area, centroid, normal = face_geometry(mesh)
    return build_dual_graph(mesh, mesh.vertices, centroid), area, centroid, normal


def test_a_closed_tetrahedron_has_every_face_pair_as_a_dual_edge():
    graph, *_ = _graph(TETRA_F)
    assert len(graph.face_a) == 6 and graph.n_boundary_edges == 0 and graph.n_nonmanifold_edges == 0
    assert graph.consistent.all()
    np.testing.assert_allclose(graph.weight, graph.weight[0])  # all alike by symmetry
    assert (graph.matrix != graph.matrix.T).nnz == 0 and graph.components()[0] == 1


def test_an_open_surface_counts_its_boundary_edges():
    graph, *_ = _graph(TETRA_F[:3])
    assert len(graph.face_a) == 3 and graph.n_boundary_edges == 3


def test_a_flipped_face_is_inconsistent_and_orient_normals_turns_it_outwards():
    faces = TETRA_F.copy()
    faces[1] = faces[1][::-1]
    graph, area, centroid, normal = _graph(faces)
    assert (~graph.consistent).sum() == 3
    oriented = orient_normals(graph, normal, centroid, area)
    outward = np.einsum("ij,ij->i", oriented, centroid)
    assert np.all(outward > 0)
    np.testing.assert_allclose(-oriented[1], normal[1])


def test_edge_lengths_are_kept_for_the_same_vertices_only():
    graph, *_ = _graph(TETRA_F)
    mesh, _ = prepare_mesh(TETRA_V, TETRA_F)
    length = graph.edge_length(mesh.vertices)
    np.testing.assert_allclose(length, np.sqrt(8.0))  # every edge of this tetrahedron
    assert graph.edge_length(mesh.vertices) is length and not length.flags.writeable
    bigger = graph.edge_length(2.0 * mesh.vertices)
    np.testing.assert_allclose(bigger, 2.0 * np.sqrt(8.0))


def test_the_matrix_built_in_linear_passes_is_scipys_own():
    # The dual graph's matrix is built row-merged (no sort of every entry, with progress
    # between the passes): the same arrays as csr_matrix from (data, (rows, cols)).
    import scipy.sparse as sp

    from pcaseg_addon.core.dual_graph import symmetric_matrix

    rng = np.random.default_rng(3)
    for m in (1, 7, 500):
        pairs = rng.integers(0, m, (3 * m, 2))
        lo, hi = pairs.min(1), pairs.max(1)
        key = np.unique((lo * m + hi)[lo != hi])
        lo, hi = key // m, key % m
        weight = rng.random(len(lo))
        expected = sp.csr_matrix((np.r_[weight, weight], (np.r_[lo, hi], np.r_[hi, lo])),
                                 shape=(m, m))
        ticks = []
        got = symmetric_matrix(lo, hi, weight, m, lambda: ticks.append(1))
        assert got.indices.dtype == expected.indices.dtype
        assert np.array_equal(got.indptr, expected.indptr)
        assert np.array_equal(got.indices, expected.indices)
        assert np.array_equal(got.data, expected.data)
        assert ticks


@pytest.mark.parametrize("shared_twice", [False, True])
def test_the_graph_built_topology_first_is_the_one_built_from_its_weights(shared_twice):
    # decompose() makes the dual graph's edges and structure while the vertices are being
    # smoothed (dual_topology) and weighs them after (weigh): the same arrays as the
    # weights' own build (every pair once, the shorter of two copies; csr_matrix's matrix).
    import scipy.sparse as sp

    from pcaseg_addon.core.dual_graph import (MIN_EDGE_WEIGHT, build_dual_graph,
                                              dual_topology, face_edge_pairs)
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    rng = np.random.default_rng(5)
    vertices = rng.random((40, 3))
    faces = [rng.choice(40, 3, replace=False) for _ in range(60)]
    if shared_twice:  # a quad and its two triangles: faces that share two edges
        faces += [[0, 1, 2, 3], [0, 1, 2], [2, 3, 0]]
    mesh, _ = prepare_mesh(vertices, faces)
    _, centroid, _ = face_geometry(mesh)
    pairs = face_edge_pairs(mesh)
    fa, fb, va, vb = pairs[:4]
    mid = 0.5 * (mesh.vertices[va] + mesh.vertices[vb])
    weight = (np.linalg.norm(centroid[fa] - mid, axis=1)
              + np.linalg.norm(mid - centroid[fb], axis=1))
    weight = np.maximum(weight, MIN_EDGE_WEIGHT * weight.max())
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    order = np.lexsort((weight, lo * mesh.n_faces + hi))
    key = (lo * mesh.n_faces + hi)[order]
    first = order[np.r_[True, key[1:] != key[:-1]]]
    assert (len(first) < len(fa)) == shared_twice
    assert (dual_topology(mesh, pairs) is None) == shared_twice
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    m = mesh.n_faces
    w = weight[first]
    expected = sp.csr_matrix((np.r_[w, w], (np.r_[lo[first], hi[first]],
                                            np.r_[hi[first], lo[first]])), shape=(m, m))
    for got, want in ((graph.face_a, fa[first]), (graph.face_b, fb[first]),
                      (graph.vertex_a, va[first]), (graph.vertex_b, vb[first]),
                      (graph.weight, w), (graph.consistent, pairs[4][first]),
                      (graph.matrix.indptr, expected.indptr),
                      (graph.matrix.indices, expected.indices),
                      (graph.matrix.data, expected.data)):
        assert got.dtype == want.dtype and np.array_equal(got, want)


def test_a_restricted_matrix_is_the_one_built_from_its_edges(monkeypatch):
    # DualGraph.restricted cuts a sub-graph out of the matrix (no sort): the same arrays as
    # csr_matrix from the kept dual edges, which the clean-up's Dijkstras and component
    # counts relied on before.
    import scipy.sparse as sp

    from bench.creatures import make_creature
    from pcaseg_addon.core.boundary import _renumbered

    c = make_creature(n_limbs=3, seed=5, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    _, centroid, _ = face_geometry(mesh)
    g = build_dual_graph(mesh, mesh.vertices, centroid)
    fa, fb, m = g.face_a, g.face_b, mesh.n_faces
    rng = np.random.default_rng(7)
    from pcaseg_addon.core import dual_graph

    for trial in range(40):
        # Both ways of building it: cut out of the matrix, and from the edges.
        monkeypatch.setattr(dual_graph, "CUT_OUT_FACES", 0 if trial % 4 else 10 ** 9)
        nodes = rng.random(m) < rng.uniform(0.02, 1.0)  # both ways: few faces, many
        either = rng.random(m) < 0.3 if trial % 2 else None
        blocked = rng.random(len(fa)) < 0.05 if trial % 3 else None
        keep = nodes[fa] & nodes[fb]
        if either is not None:
            keep &= either[fa] | either[fb]
        if blocked is not None:
            keep &= ~blocked
        w = g.weight[keep]
        a, b = fa[keep], fb[keep]
        expected = sp.csr_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(m, m))
        got = g.restricted(nodes, either, blocked)
        assert np.array_equal(got.indptr, expected.indptr)
        assert np.array_equal(got.indices, expected.indices)
        assert np.array_equal(got.data, expected.data)
        one_way, upper = g.restricted(nodes, either, blocked, one_way=True), sp.triu(expected, 1)
        upper = upper.tocsr()
        assert np.array_equal(one_way.indptr, upper.indptr)
        assert np.array_equal(one_way.indices, upper.indices)
        assert np.array_equal(one_way.data, upper.data)
        # ... and the vertices of those edges numbered as np.unique numbers them.
        va, vb = g.vertex_a[keep], g.vertex_b[keep]
        ids, inverse = np.unique(np.r_[va, vb], return_inverse=True)
        got_ids, ia, ib = _renumbered(va, vb)
        assert np.array_equal(got_ids, ids) and np.array_equal(np.r_[ia, ib], inverse)


def test_edge_midpoints_are_computed_when_asked_for_and_the_same_floats():
    """The part tree asks for a few of the dual edges' midpoints: each row asked for (by
    index or by mask) is what the whole (d, 3) array would hold, bit for bit."""
    from test_robustness import icosphere

    sphere, triangles = icosphere(3)
    mesh = prepare_mesh(sphere * (1.0 + 0.3 * np.sin(5 * sphere[:, :1])), triangles)[0]
    _, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    whole = (mesh.vertices[graph.vertex_a] + mesh.vertices[graph.vertex_b]) * 0.5
    mid = graph.edge_midpoints(mesh.vertices)
    some = np.arange(0, len(whole), 7)
    assert np.array_equal(mid[some], whole[some])
    mask = np.zeros(len(whole), bool)
    mask[some] = True
    assert np.array_equal(mid[mask], whole[mask])
    assert mid[some[:0]].shape == (0, 3)
