"""The dual graph: faces joined across shared edges, weights, orientation (core/dual_graph.py)."""

import numpy as np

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
