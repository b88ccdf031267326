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
