"""The protrusion degree mu (Eq. 4) and its normalisation (Eq. 5) (core/protrusion.py)."""

import numpy as np
import pytest
import scipy.sparse as sp

from pcaseg_addon.core import protrusion


def _path(n):
    """A chain of n faces one unit apart, as a dual-graph adjacency matrix."""
    i = np.arange(n - 1)
    w = np.ones(n - 1)
    return sp.csr_matrix((np.r_[w, w], (np.r_[i, i + 1], np.r_[i + 1, i])), shape=(n, n))


def test_exact_mu_is_the_area_weighted_sum_of_geodesics():
    mu = protrusion.exact_mu(_path(5), np.ones(5))
    np.testing.assert_allclose(mu, [10, 7, 6, 7, 10])  # sum_j |i - j|


def test_sampled_mu_with_every_face_as_a_base_is_exact():
    n = 9
    centroid = np.column_stack([np.arange(n), np.zeros(n), np.zeros(n)]).astype(float)
    area = np.linspace(1, 2, n)
    approx = protrusion.protrusion_mu(_path(n), area, centroid, k=n)
    exact = protrusion.exact_mu(_path(n), area)
    np.testing.assert_allclose(approx / approx.max(), exact / exact.max(), rtol=1e-9)


def test_the_first_base_is_the_face_farthest_from_the_centre():
    centroid = np.array([(0, 0, 0), (1, 0, 0), (5, 0, 0), (-2, 0, 0)], float)
    assert protrusion.first_base(np.ones(4), centroid) == 2


def test_normalisation_by_range_or_by_max():
    mu = np.array([2.0, 3.0, 6.0])
    np.testing.assert_allclose(protrusion.normalise_protrusion(mu), [0, 0.25, 1])
    np.testing.assert_allclose(protrusion.normalise_protrusion(mu, "max"), [0, 1 / 6, 4 / 6])
    np.testing.assert_array_equal(protrusion.normalise_protrusion(np.full(3, 4.0)), np.zeros(3))


def _grid(n, weights):
    """An n x n grid of nodes, 4-neighbours, each edge once per direction with `weights`."""
    node = np.arange(n * n).reshape(n, n)
    a = np.r_[node[:, :-1].ravel(), node[:-1, :].ravel()]
    b = np.r_[node[:, 1:].ravel(), node[1:, :].ravel()]
    w = weights(len(a))
    return sp.csr_matrix((np.r_[w, w], (np.r_[a, b], np.r_[b, a])), shape=(n * n, n * n))


def _dijkstra(matrix, seed):
    import scipy.sparse.csgraph as csgraph

    dist, _, source = csgraph.dijkstra(matrix, directed=True, indices=seed, min_only=True,
                                       return_predecessors=True)
    return dist, source


def test_voronoi_cells_are_the_dijkstras_without_ties():
    matrix = _grid(40, lambda e: np.random.default_rng(1).uniform(0.5, 1.5, e))
    seed = np.random.default_rng(2).choice(1600, 30, replace=False)
    dist, source = protrusion._relaxed_voronoi(matrix, seed)
    assert not protrusion._tied(matrix, seed, dist, source)
    for got, want in zip(protrusion._voronoi((matrix, seed)), _dijkstra(matrix, seed)):
        assert got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)


def test_voronoi_cells_with_ties_are_the_dijkstras():
    # Unit weights: many nodes are as near to two seeds; the Dijkstra's heap decides.
    matrix = _grid(40, np.ones)
    seed = np.random.default_rng(3).choice(1600, 30, replace=False)
    assert protrusion._tied(matrix, seed, *protrusion._relaxed_voronoi(matrix, seed))
    for got, want in zip(protrusion._voronoi((matrix, seed)), _dijkstra(matrix, seed)):
        np.testing.assert_array_equal(got, want)


def test_voronoi_of_a_graph_in_pieces_leaves_the_other_piece_unreached():
    matrix = sp.block_diag([_path(4), _path(3)]).tocsr()
    dist, source = protrusion._voronoi((matrix, np.array([1])))
    np.testing.assert_array_equal(dist, [1, 0, 1, 2, np.inf, np.inf, np.inf])
    np.testing.assert_array_equal(source, [1, 1, 1, 1, -9999, -9999, -9999])


@pytest.mark.parametrize("n_groups", [7, 300, 70000])  # 70,000: past the radix sort
def test_first_least_is_the_first_index_at_each_group_s_minimum(n_groups):
    rng = np.random.default_rng(n_groups)
    group = np.r_[np.arange(n_groups), rng.integers(0, n_groups, 5 * n_groups)]
    rng.shuffle(group)
    value = rng.integers(0, 4, len(group)).astype(float)  # many ties
    least = np.full(n_groups, np.inf)
    np.minimum.at(least, group, value)
    want = np.full(n_groups, len(group))
    at_least = np.flatnonzero(value == least[group])
    np.minimum.at(want, group[at_least], at_least)
    np.testing.assert_array_equal(protrusion._first_least(group, value, n_groups), want)


@pytest.mark.parametrize("n", [5, 70000])  # 70,000: past the 16-bit radix sorts
def test_stable_order_is_the_stable_argsort_of_the_pairs(n):
    rng = np.random.default_rng(n)
    a, b = rng.integers(0, n, (2, 20000))
    np.testing.assert_array_equal(protrusion._stable_order(a, b, n),
                                  np.argsort(a * np.int64(n) + b, kind="stable"))
