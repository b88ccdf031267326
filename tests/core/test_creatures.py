"""Generated creatures are clean closed surfaces with sensible ground-truth parts."""

import functools

import numpy as np
import pytest
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from bench.creatures import Creature, make_creature

SEEDS = range(20)


def n_limbs_for(seed):
    return 2 + seed % 7  # cycles through 2..8


@functools.lru_cache(maxsize=None)
def creature(seed):
    return make_creature(n_limbs=n_limbs_for(seed), seed=seed)


def undirected_edges(faces):
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    return np.sort(directed, axis=1), directed


def n_components(n_nodes, pairs):
    graph = sparse.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n_nodes, n_nodes))
    return connected_components(graph, directed=False)[0]


def face_adjacency(faces):
    """Pairs of faces sharing an edge (the mesh is closed and manifold)."""
    edges, _ = undirected_edges(faces)
    order = np.lexsort(edges.T[::-1])
    face_of = np.repeat(np.arange(len(faces)), 3)[order]
    return face_of.reshape(-1, 2)  # each edge's two faces are adjacent after sorting


def face_areas(vertices, faces):
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return 0.5 * np.linalg.norm(cross, axis=1)


@pytest.mark.parametrize("seed", SEEDS)
def test_arrays(seed):
    c = creature(seed)
    assert isinstance(c, Creature)
    assert c.vertices.dtype == np.float64 and c.vertices.shape[1] == 3
    assert c.faces.dtype == np.int64 and c.faces.shape[1] == 3
    assert c.labels.shape == (len(c.faces),) and np.issubdtype(c.labels.dtype, np.integer)
    assert c.n_parts == n_limbs_for(seed)
    assert np.all(np.isfinite(c.vertices))
    assert np.array_equal(np.unique(c.faces), np.arange(len(c.vertices)))  # no loose vertices


@pytest.mark.parametrize("seed", SEEDS)
def test_closed_oriented_manifold_sphere(seed):
    c = creature(seed)
    edges, directed = undirected_edges(c.faces)
    unique_edges, uses = np.unique(edges, axis=0, return_counts=True)
    assert np.all(uses == 2), "every edge is shared by exactly two faces"
    assert len(np.unique(directed, axis=0)) == len(directed), "each directed edge appears once"
    assert len(c.vertices) - len(unique_edges) + len(c.faces) == 2, "Euler characteristic"
    assert n_components(len(c.vertices), unique_edges) == 1


@pytest.mark.parametrize("seed", SEEDS)
def test_faces_have_area_and_volume_is_positive(seed):
    c = creature(seed)
    areas = face_areas(c.vertices, c.faces)
    assert areas.min() > 1e-3 * areas.mean()
    corners = c.vertices[c.faces]
    volume = np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0
    assert volume > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_deterministic(seed):
    first, again = creature(seed), make_creature(n_limbs=n_limbs_for(seed), seed=seed)
    assert np.array_equal(first.vertices, again.vertices)
    assert np.array_equal(first.faces, again.faces)
    assert np.array_equal(first.labels, again.labels)


@pytest.mark.parametrize("seed", SEEDS)
def test_every_part_present_with_a_sensible_share(seed):
    c = creature(seed)
    share = np.bincount(c.labels, minlength=c.n_parts + 1) / len(c.labels)
    assert len(share) == c.n_parts + 1
    assert share[0] >= 0.20
    assert share[1:].min() >= 0.01


@pytest.mark.parametrize("seed", SEEDS)
def test_each_part_is_one_patch(seed):
    c = creature(seed)
    pairs = face_adjacency(c.faces)
    same_part = c.labels[pairs[:, 0]] == c.labels[pairs[:, 1]]
    for part in range(c.n_parts + 1):
        in_part = np.nonzero(c.labels == part)[0]
        local = np.full(len(c.faces), -1)
        local[in_part] = np.arange(len(in_part))
        inner = pairs[same_part & (c.labels[pairs[:, 0]] == part)]
        assert n_components(len(in_part), local[inner]) == 1, f"part {part} is split"


def edges_crossing_faces(vertices, faces):
    """Number of (edge, face) pairs, not sharing a vertex, where the edge pierces the face."""
    edges = np.unique(undirected_edges(faces)[0], axis=0)
    edge_length = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    centroids = vertices[faces].mean(axis=1)
    face_reach = np.linalg.norm(vertices[faces] - centroids[:, None], axis=2).max()
    # a crossing point is within half an edge of the edge's middle and within reach of the centroid
    near = cKDTree(centroids).query_ball_point(vertices[edges].mean(axis=1), 0.5 * edge_length + face_reach)
    edge_i = np.repeat(np.arange(len(edges)), [len(n) for n in near])
    face_i = np.concatenate([np.asarray(n, dtype=np.int64) for n in near])
    apart = ~(edges[edge_i][:, :, None] == faces[face_i][:, None, :]).any(axis=(1, 2))
    edge_i, face_i = edge_i[apart], face_i[apart]
    # Moller-Trumbore, for the segment between the edge's ends
    start, end = vertices[edges[edge_i, 0]], vertices[edges[edge_i, 1]]
    a, b, c = (vertices[faces[face_i, k]] for k in range(3))
    ray, e1, e2 = end - start, b - a, c - a
    h = np.cross(ray, e2)
    det = np.einsum("ij,ij->i", e1, h)
    inv = 1.0 / np.where(det == 0, 1.0, det)
    s = start - a
    u = np.einsum("ij,ij->i", s, h) * inv
    q = np.cross(s, e1)
    v = np.einsum("ij,ij->i", ray, q) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    return int(np.sum((det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)))


def test_intersection_check_catches_overlaps():
    c = make_creature(n_limbs=2, seed=0, resolution=20)
    doubled = np.concatenate([c.vertices, c.vertices + [0.3, 0.1, 0.0]])
    assert edges_crossing_faces(doubled, np.concatenate([c.faces, c.faces + len(c.vertices)])) > 0


@pytest.mark.parametrize("seed", [0, 6, 13])  # 2, 8 and 8 limbs; the check is the slow one
def test_no_self_intersections(seed):
    c = creature(seed)
    assert edges_crossing_faces(c.vertices, c.faces) == 0


def test_resolution_scales_face_count():
    coarse = make_creature(n_limbs=3, seed=1, resolution=20)
    fine = make_creature(n_limbs=3, seed=1, resolution=40)
    assert 3.0 < len(fine.faces) / len(coarse.faces) < 5.0


def test_without_limbs_it_is_all_body():
    c = make_creature(n_limbs=0, seed=2, resolution=24)
    assert c.n_parts == 0 and np.all(c.labels == 0)


@pytest.mark.parametrize("kwargs", [dict(n_limbs=9), dict(n_limbs=-1), dict(resolution=8)])
def test_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        make_creature(**kwargs)
