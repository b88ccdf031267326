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


# ---------------------------------------------------------------------------- harder creatures

from bench.creatures import HARD_LIMB_RADIUS, hard_creature  # noqa: E402

HARD = range(12)  # a sample of the 40 of the benchmark set: every limb count, with/without head


@functools.lru_cache(maxsize=None)
def hard(index):
    return hard_creature(index)


@functools.lru_cache(maxsize=None)
def with_hands(seed):
    return make_creature(n_limbs=2 + 2 * (seed % 2), seed=seed, segments=(2, 3), fingers=(3, 5),
                         symmetric=seed % 2 == 0, head=seed < 2, max_bend_degrees=45)


def tree_creatures():
    return [("hard", i) for i in HARD] + [("hands", s) for s in range(3)]


def get(kind, key):
    return hard(key) if kind == "hard" else with_hands(key)


def mirror_consistency(c, labels):
    """Share of the area whose mirror image carries the mirrored label (pairs swapped)."""
    normal, offset = c.mirror_plane[:3], c.mirror_plane[3]
    centroids = c.vertices[c.faces].mean(axis=1)
    image = centroids - 2.0 * (centroids @ normal - offset)[:, None] * normal
    _, nearest = cKDTree(centroids).query(image)
    swap = np.arange(labels.max() + 1)
    swap[c.mirror_pairs[:, 0]], swap[c.mirror_pairs[:, 1]] = c.mirror_pairs[:, 1], c.mirror_pairs[:, 0]
    area = face_areas(c.vertices, c.faces)
    return area[swap[labels] == labels[nearest]].sum() / area.sum()


@pytest.mark.parametrize("kind,key", tree_creatures())
def test_tree_creatures_are_closed_spheres(kind, key):
    c = get(kind, key)
    edges, directed = undirected_edges(c.faces)
    unique_edges, uses = np.unique(edges, axis=0, return_counts=True)
    assert np.all(uses == 2)
    assert len(np.unique(directed, axis=0)) == len(directed)
    assert len(c.vertices) - len(unique_edges) + len(c.faces) == 2
    assert face_areas(c.vertices, c.faces).min() > 1e-4 * face_areas(c.vertices, c.faces).mean()


@pytest.mark.parametrize("kind,key", tree_creatures())
def test_leaf_tree_is_consistent(kind, key):
    c = get(kind, key)
    n_leaves = len(c.leaf_names)
    assert c.leaf_parent.shape == c.leaf_part.shape == (n_leaves,) and c.joints.shape == (n_leaves, 3)
    assert c.leaf_parent[0] == -1 and c.leaf_part[0] == 0 and np.all(np.isnan(c.joints[0]))
    assert np.all((c.leaf_parent[1:] >= 0) & (c.leaf_parent[1:] < np.arange(1, n_leaves)))
    # a leaf's parent is the body or a leaf of the same part
    parent = c.leaf_parent[1:]
    assert np.all((parent == 0) | (c.leaf_part[parent] == c.leaf_part[1:]))
    assert np.array_equal(c.labels, c.leaf_part[c.leaf_labels])
    assert np.array_equal(np.unique(c.leaf_labels), np.arange(n_leaves)), "every leaf has faces"
    assert np.array_equal(np.unique(c.labels), np.arange(c.n_parts + 1))
    assert np.all(np.isfinite(c.joints[1:]))


@pytest.mark.parametrize("kind,key", tree_creatures())
def test_joints_lie_on_the_border_with_the_parent(kind, key):
    """Each joint centre is within about a radius of the faces where the leaf meets its parent."""
    c = get(kind, key)
    pairs = face_adjacency(c.faces)
    la, lb = c.leaf_labels[pairs[:, 0]], c.leaf_labels[pairs[:, 1]]
    centroids = c.vertices[c.faces].mean(axis=1)
    extent = np.ptp(c.vertices, axis=0).max()
    for leaf in range(1, len(c.leaf_names)):
        parent = c.leaf_parent[leaf]
        border = ((la == leaf) & (lb == parent)) | ((la == parent) & (lb == leaf))
        assert border.any(), f"leaf {leaf} ({c.leaf_names[leaf]}) does not touch its parent"
        ring = centroids[pairs[border, 0]]
        radius = np.linalg.norm(ring - ring.mean(axis=0), axis=1).max()
        assert np.linalg.norm(ring.mean(axis=0) - c.joints[leaf]) < radius + 0.05 * extent


@pytest.mark.parametrize("index", HARD)
def test_hard_creatures_have_what_the_issue_asks(index):
    c = hard(index)
    n_limbs = 2 + index % 7
    has_head = index % 2 == 0
    assert c.n_parts == n_limbs + has_head
    names = set(c.leaf_names)
    assert ("head" in names and "neck" in names) == has_head
    assert c.symmetric == (index % 4 != 3)


def test_hard_set_spans_thick_short_and_bent_limbs():
    """Over the sample: some limb is at least 0.45 body radii thick, some sticks out at most
    2.5 of its radii, some has three segments."""
    thick = short = three = False
    for index in HARD:
        c = hard(index)
        centroids = c.vertices[c.faces].mean(axis=1)
        for leaf in np.flatnonzero((c.leaf_parent == 0) & (np.char.startswith(c.leaf_names, "segment"))):
            part = c.leaf_part[leaf]
            ring_faces = c.leaf_labels == leaf
            root = c.joints[leaf]
            radius = np.median(np.linalg.norm(centroids[ring_faces] - root, axis=1)[:50])
            reach = np.linalg.norm(centroids[c.labels == part] - root, axis=1).max()
            thick |= radius >= 0.4 * HARD_LIMB_RADIUS[1] * 2
            short |= reach <= 2.5 * radius
        three |= "segment 3" in c.leaf_names
    assert thick and short and three


@pytest.mark.parametrize("kind,key", [k for k in tree_creatures() if get(*k).symmetric])
def test_symmetric_creatures_are_mirror_images(kind, key):
    c = get(kind, key)
    normal, offset = c.mirror_plane[:3], c.mirror_plane[3]
    assert abs(np.linalg.norm(normal) - 1) < 1e-12
    image = c.vertices - 2.0 * (c.vertices @ normal - offset)[:, None] * normal
    gap, _ = cKDTree(c.vertices).query(image)
    edge = np.linalg.norm(c.vertices[c.faces[:, 0]] - c.vertices[c.faces[:, 1]], axis=1).mean()
    assert np.percentile(gap, 99) < edge
    assert mirror_consistency(c, c.labels) >= 0.97
    assert mirror_consistency(c, c.leaf_part[c.leaf_labels]) >= 0.97
    assert len(c.mirror_pairs) == (c.n_parts - ("head" in c.leaf_names)) // 2


def test_hands_have_three_to_five_fingers_on_palms():
    for seed in range(3):
        c = with_hands(seed)
        names = np.array(c.leaf_names)
        for palm in np.flatnonzero(names == "palm"):
            fingers = np.flatnonzero(c.leaf_parent == palm)
            assert 3 <= len(fingers) <= 5
            assert all(names[f].startswith("finger") for f in fingers)
            assert c.leaf_names[c.leaf_parent[palm]].startswith("segment")


def test_tree_creatures_are_deterministic():
    a, b = hard_creature(5), hard(5)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.leaf_labels, b.leaf_labels)


def test_legacy_creatures_get_a_one_level_tree():
    c = creature(3)
    assert len(c.leaf_names) == c.n_parts + 1 and np.array_equal(c.leaf_labels, c.labels)
    assert np.all(c.leaf_parent[1:] == 0) and c.mirror_plane is None


def test_limbs_with_hands_bend_at_their_joints():
    """A limb with a hand bends at its joints like one without (the fingers start inside
    the palm and once failed the clearance check against their own limb every time, so
    every limb with a hand fell back to straight segments)."""
    for seed in range(3):
        c = with_hands(seed)
        names = np.array(c.leaf_names)
        for palm in np.flatnonzero(names == "palm"):
            chain = [palm]
            while c.leaf_parent[chain[-1]] > 0:
                chain.append(c.leaf_parent[chain[-1]])
            points = c.joints[chain[::-1]]  # exit from the body, elbows, wrist
            pieces = np.diff(points, axis=0)
            pieces /= np.linalg.norm(pieces, axis=1)[:, None]
            turns = np.degrees(np.arccos(np.clip((pieces[1:] * pieces[:-1]).sum(1), -1, 1)))
            assert len(turns) and turns.max() > 15, (seed, turns)
