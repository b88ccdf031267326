"""The border clean-up (core/boundary.py, §3) moves borders, not parts."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from bench.creatures import make_creature
from pcaseg_addon.core import decompose


def _pieces(faces, labels):
    """Number of edge-connected pieces of each label."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    face = np.tile(np.arange(len(faces)), 3)
    key = np.sort(edges, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, face = key[order], face[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    a, b = face[:-1][same], face[1:][same]
    keep = labels[a] == labels[b]
    m = len(faces)
    graph = sp.coo_matrix((np.ones(keep.sum()), (a[keep], b[keep])), shape=(m, m))
    _, piece = connected_components(graph, directed=False)
    return [len(np.unique(piece[labels == k])) for k in range(int(labels.max()) + 1)]


@pytest.mark.parametrize("seed", [1, 2])
def test_clean_up_keeps_the_parts_whole_and_moves_only_borders(seed):
    c = make_creature(n_limbs=4, seed=seed, resolution=16)
    raw = decompose(c.vertices, c.faces, boundary_cleanup=False)
    clean = decompose(c.vertices, c.faces, boundary_cleanup=True)
    assert clean.n_parts == raw.n_parts >= 3
    assert not np.array_equal(clean.labels, raw.labels)  # it did move borders
    assert _pieces(c.faces, clean.labels)[1:] == [1] * clean.n_parts  # each part one piece
    # Only faces near the borders change: most of every part stays where it was.
    assert (clean.labels == raw.labels).mean() > 0.9


def _grid(n=24):
    """A flat n x n grid of triangles and each face's cell (column, row)."""
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    faces, cell = [], []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            faces += [[a, b, c], [a, c, d]]
            cell += [(i, j), (i, j)]
    return vertices, np.array(faces), np.array(cell)


def test_an_open_border_becomes_a_shortest_path_between_its_ends():
    from bench.metrics import SegmentationEvaluator
    from pcaseg_addon.core.boundary import clean_open_borders
    from pcaseg_addon.core.dual_graph import build_dual_graph
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    vertices, faces, cell = _grid()
    # Body on the left; parts 1 (top) and 2 (bottom) on the right, their border saw-toothed
    # between two ends where the body begins and where the grid ends.
    labels = np.where(cell[:, 0] < 8, 0, np.where(cell[:, 1] >= 12 + (cell[:, 0] % 2), 1, 2))
    mesh, _ = prepare_mesh(vertices, faces)
    _, centroid, normal = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    area, centroid, normal = face_geometry(mesh)
    clean = clean_open_borders(labels, graph, mesh.vertices, centroid, normal, area)
    evaluator = SegmentationEvaluator(vertices, faces)
    before, after = evaluator.border_jaggedness(labels), evaluator.border_jaggedness(clean)
    assert before.max() > 1.15 and after.max() < 1.02
    assert np.array_equal(clean == 0, labels == 0)  # only the two labels' own faces moved
    assert _pieces(faces, clean) == [1, 1, 1]
    assert abs((clean == 1).sum() - (labels == 1).sum()) <= 20
