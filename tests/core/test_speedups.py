"""The fast paths give what the straightforward code gives; the patch-graph protrusion
(used above protrusion.FINE_MAX_FACES faces) stays close to the dual-graph one and
invariant. No timing here: speed is measured by `python -m bench.benchmark`."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from pcaseg_addon.core import boundary, decompose, protrusion
from bench.creatures import make_creature
from pcaseg_addon.core.dual_graph import build_dual_graph, face_edge_pairs
from pcaseg_addon.core.mesh import face_geometry, prepare_mesh, unique_edges, unique_rows
from bench.metrics import rand_index_error


@pytest.mark.parametrize("ticking", [False, True])
def test_unique_rows_is_np_unique_axis_0(ticking, monkeypatch):
    from pcaseg_addon.core import cores

    if ticking:  # its gathers in slices, here small ones
        monkeypatch.setattr(cores, "SLICE_ROWS", 17)
    rng = np.random.default_rng(0)
    for trial in range(50):
        n = int(rng.integers(1, 300))
        x = rng.integers(-3, 3, (n, 3)).astype(float) * rng.choice([1.0, 0.5, -1.0])
        x[rng.random(n) < 0.2, 1] = -0.0  # -0.0 and 0.0 are one position
        expected, inverse = np.unique(x, axis=0, return_inverse=True)
        got, got_inverse = unique_rows(x, (lambda: None) if ticking else None)
        assert np.array_equal(got, expected)
        assert np.array_equal(got_inverse, np.asarray(inverse).ravel())


def test_unique_edges_is_np_unique_of_the_pairs():
    c = make_creature(n_limbs=3, seed=2, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    cv = mesh.corner_vertex
    a, b = cv, cv[mesh.corner_next]
    expected = np.unique(np.stack([np.minimum(a, b), np.maximum(a, b)], 1), axis=0)
    assert np.array_equal(unique_edges(mesh), expected)


def _reference_pairs(mesh):
    """Face pairs per shared edge, the slow obvious way."""
    faces_of = {}
    cv, start = mesh.corner_vertex, mesh.face_start
    for f in range(mesh.n_faces):
        poly = cv[start[f]:start[f + 1]]
        for i in range(len(poly)):
            u, w = int(poly[i]), int(poly[(i + 1) % len(poly)])
            faces_of.setdefault((min(u, w), max(u, w)), []).append((f, u < w))
    pairs = set()
    for (lo, hi), fs in faces_of.items():
        for i in range(len(fs)):
            for j in range(i + 1, len(fs)):
                if fs[i][0] != fs[j][0]:
                    pairs.add((fs[i][0], fs[j][0], lo, hi, fs[i][1] != fs[j][1]))
    return pairs


@pytest.mark.parametrize("kind", ["triangles", "mixed", "non-manifold"])
def test_face_edge_pairs_match_a_reference(kind):
    rng = np.random.default_rng(1)
    if kind == "triangles":
        c = make_creature(n_limbs=2, seed=4, resolution=16)
        v, f = c.vertices, c.faces.copy()
        flip = rng.random(len(f)) < 0.2
        f[flip] = f[flip][:, ::-1]
    elif kind == "mixed":
        v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1],
                      [1, 1, 1], [0, 1, 1], [0.5, 0.5, 4.0]], float)
        f = [[0, 3, 2, 1], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7],
             [4, 5, 8], [5, 6, 8], [6, 7, 8], [7, 4, 8]]
    else:
        v = rng.random((8, 3))
        f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [2, 1, 5], [5, 1, 2], [3, 2, 1], [6, 7, 0]])
    mesh, _ = prepare_mesh(v, f)
    fa, fb, va, vb, consistent, _, _ = face_edge_pairs(mesh)
    got = set(zip(fa.tolist(), fb.tolist(), va.tolist(), vb.tolist(), consistent.tolist()))
    assert got == _reference_pairs(mesh)


def _random_sheets(rng, nv, n_edges):
    """A random two-sheeted graph like boundary._cut_band builds, and its sources."""
    la = rng.integers(0, nv, n_edges)
    lb = rng.integers(0, nv, n_edges)
    keep = la != lb
    la, lb = la[keep], lb[keep]
    flips = rng.random(len(la)) < 0.15
    w = rng.choice([1.0, 2.0, 3.0], len(la))  # integer weights: many exact ties
    b0 = np.where(flips, lb + nv, lb)
    b1 = np.where(flips, lb, lb + nv)
    sheets = sp.csr_matrix((np.r_[w, w, w, w], (np.r_[la, b0, la + nv, b1],
                                                 np.r_[b0, la, b1, la + nv])),
                           shape=(2 * nv, 2 * nv))
    return sheets, np.unique(np.r_[la[flips], lb[flips]])


def test_the_two_sheets_built_as_blocks_are_csr_matrix_s_own():
    # Like a mesh's band: short rows, a few vertex pairs repeated (non-manifold edges).
    rng = np.random.default_rng(1)
    for trial in range(200):
        nv = int(rng.integers(2, 400))
        a = rng.integers(0, nv, int(rng.integers(1, nv + 2)))
        b = rng.integers(0, nv, len(a))
        a, b = a[a != b], b[a != b]
        again = rng.random(len(a)) < 0.05
        a, b = np.r_[a, a[again], b[again]], np.r_[b, b[again], a[again]]
        flips = rng.random(len(a)) < 0.3
        w = rng.random(len(a))
        b0, b1 = np.where(flips, b + nv, b), np.where(flips, b, b + nv)
        expected = sp.csr_matrix((np.r_[w, w, w, w], (np.r_[a, b0, a + nv, b1],
                                                       np.r_[b0, a, b1, a + nv])),
                                 shape=(2 * nv, 2 * nv))
        got = boundary._two_sheets(a, b, w, flips, nv)
        assert got.indices.dtype == expected.indices.dtype
        assert np.array_equal(got.indptr, expected.indptr)
        assert np.array_equal(got.indices, expected.indices)
        assert np.array_equal(got.data, expected.data)


def test_shortest_loop_is_the_argmin_over_every_source():
    rng = np.random.default_rng(3)
    for trial in range(60):
        nv = int(rng.integers(3, 60))
        sheets, sources = _random_sheets(rng, nv, int(rng.integers(nv, 4 * nv)))
        if not len(sources):
            continue
        d, p = csgraph.dijkstra(sheets, directed=True, indices=sources, return_predecessors=True)
        loop = d[np.arange(len(sources)), sources + nv]
        best = int(np.argmin(loop))
        got, length, pred = boundary._shortest_loop(sheets, sources, nv)
        assert got == best and (length == loop[best] or not np.isfinite(loop[best]))
        if np.isfinite(loop[best]):
            assert np.array_equal(pred, p[best])


def test_shortest_loop_with_many_ties_and_far_sources():
    # Integer weights on a long thin band: many loops of one length, sources far apart.
    rng = np.random.default_rng(5)
    for trial in range(40):
        nv = int(rng.integers(20, 120))
        sheets, sources = _random_sheets(rng, nv, 3 * nv)
        if not len(sources):
            continue
        d, p = csgraph.dijkstra(sheets, directed=True, indices=sources,
                                return_predecessors=True)
        loop = d[np.arange(len(sources)), sources + nv]
        best = int(np.argmin(loop))
        got, length, pred = boundary._shortest_loop(sheets, sources, nv)
        assert got == best
        if np.isfinite(loop[best]):
            assert length == loop[best] and np.array_equal(pred, p[best])


def _region_side(band, inside, outside, graph, crossable):
    """_inner_side the straightforward way: the components of the whole region (band,
    interior, outside) without the band's dual edges that are not crossable."""
    fa, fb = graph.face_a, graph.face_b
    region = band | inside | outside
    crossing = np.zeros(len(fa), bool)
    crossing[crossable] = True
    keep = region[fa] & region[fb] & (~(band[fa] | band[fb]) | crossing)
    m = len(band)
    links = sp.coo_matrix((np.ones(np.count_nonzero(keep)), (fa[keep], fb[keep])),
                          shape=(m, m))
    _, comp = csgraph.connected_components(links, directed=False)
    part_comp = np.zeros(comp.max() + 1, bool)
    part_comp[comp[inside]] = True
    side = part_comp[comp] & region
    return None if (side & outside).any() else side & band


@pytest.mark.parametrize("seed, n_limbs", [(1, 3), (8, 5)])
def test_the_band_s_side_is_the_region_s_component(seed, n_limbs, monkeypatch):
    # Creatures 1 and 8 have bands whose loop does not separate (None) besides cut ones.
    inner, fill = boundary._inner_side, boundary._fill_band_holes
    seen = []

    def checked_inner(band, inside, outside, graph, crossable, tick=None):
        got = inner(band, inside, outside, graph, crossable, tick or boundary.no_tick)
        expected = _region_side(band, inside, outside, graph, crossable)
        assert (got is None) == (expected is None)
        assert got is None or np.array_equal(got, expected)
        seen.append(got is None)
        return got

    def checked_fill(graph, band, inside, outside, movable, m, *args):
        out = fill(graph, band, inside, outside, movable, m, *args)
        _, inside, outside, touch = out
        fa, fb = graph.face_a, graph.face_b
        joined = (inside[fa] & outside[fb]) | (outside[fa] & inside[fb])
        assert touch == bool(joined.any())
        return out

    monkeypatch.setattr(boundary, "_inner_side", checked_inner)
    monkeypatch.setattr(boundary, "_fill_band_holes", checked_fill)
    c = make_creature(n_limbs=n_limbs, seed=seed, resolution=16)
    decompose(c.vertices, c.faces, depth=1, cores=1)
    assert True in seen and False in seen


def test_sides_touching_off_the_band_are_told():
    # A flat grid: interior | band | outside across it, then half the band made interior,
    # so that the interior touches the outside off the band (as on venus.off's parts).
    n = 12
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    corner = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    faces = np.r_[np.stack([corner, corner + n + 1, corner + n + 2], 1),
                  np.stack([corner, corner + n + 2, corner + 1], 1)]
    mesh, _ = prepare_mesh(vertices, faces)
    _, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    m = len(centroid)
    inside = centroid[:, 0] < 4
    band = ~inside & (centroid[:, 0] < 6)
    outside = ~inside & ~band
    movable = np.ones(m, bool)
    *_, touch = boundary._fill_band_holes(graph, band, inside, outside, movable, m)
    assert not touch
    joined = band & (centroid[:, 1] < 6)
    *_, touch = boundary._fill_band_holes(graph, band & ~joined, inside | joined, outside,
                                          movable, m)
    assert touch


def _graph(c):
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    area, centroid, _ = face_geometry(mesh)
    return build_dual_graph(mesh, mesh.vertices, centroid), area, centroid


def _normalised(mu):
    return (mu - mu.min()) / np.ptp(mu)


def test_patch_graph_edges_are_true_path_lengths(monkeypatch):
    c = make_creature(n_limbs=4, seed=1, resolution=20)
    graph, area, centroid = _graph(c)
    cells = protrusion.patch_graph(graph.matrix, area, centroid, 800, grids=2)
    assert np.allclose(cells.area.sum(), area.sum())
    assert (cells.matrix != cells.matrix.T).nnz == 0
    assert csgraph.connected_components(cells.matrix, directed=False)[0] == 1
    seeds = cells.seed
    exact = csgraph.dijkstra(graph.matrix, indices=seeds[:50])[:, seeds]
    coarse = csgraph.dijkstra(cells.matrix, indices=np.arange(50))
    assert np.all(coarse >= exact - 1e-9)  # paths through seeds: never shorter
    assert np.median(coarse / np.where(exact > 0, exact, 1)) < 1.1


def test_patch_graph_protrusion_is_close_to_the_dual_graph_one(monkeypatch):
    c = make_creature(n_limbs=5, seed=0, resolution=24)
    graph, area, centroid = _graph(c)
    fine = _normalised(protrusion.protrusion_mu(graph.matrix, area, centroid))
    monkeypatch.setattr(protrusion, "PATCH_CELLS", 2000)
    patch = _normalised(protrusion.protrusion_mu(graph.matrix, area, centroid, fine_max_faces=0))
    assert np.abs(patch - fine).mean() < 0.015
    assert np.abs(patch - fine).max() < 0.08


def test_patch_graph_protrusion_is_invariant(monkeypatch):
    monkeypatch.setattr(protrusion, "PATCH_CELLS", 2000)
    c = make_creature(n_limbs=5, seed=0, resolution=24)
    reference = None
    q, _ = np.linalg.qr(np.random.default_rng(7).normal(size=(3, 3)))
    for v in (c.vertices, c.vertices + [12.5, -3.0, 100.0], c.vertices * 37.0,
              c.vertices @ (q * np.sign(np.linalg.det(q))).T):
        mesh, _ = prepare_mesh(v, c.faces)
        area, centroid, _ = face_geometry(mesh)
        graph = build_dual_graph(mesh, mesh.vertices, centroid)
        p = _normalised(protrusion.protrusion_mu(graph.matrix, area, centroid, fine_max_faces=0))
        reference = p if reference is None else reference
        assert np.abs(p - reference).max() < 1e-9


def _subdivide(vertices, faces):
    n = len(vertices)
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    key, inverse = np.unique(edges[:, 0] * n + edges[:, 1], return_inverse=True)
    vertices = np.vstack([vertices, 0.5 * (vertices[key // n] + vertices[key % n])])
    m01, m12, m20 = (n + inverse).reshape(-1, 3).T
    a, b, c = faces.T
    new = np.stack([np.stack(t, 1) for t in ((a, m01, m20), (b, m12, m01), (c, m20, m12),
                                              (m01, m12, m20))], 1)
    return vertices, new.reshape(-1, 3)


def test_a_large_creature_through_the_patch_graph():
    c = make_creature(n_limbs=4, seed=3)
    v, f = _subdivide(c.vertices, c.faces)
    assert len(f) > protrusion.FINE_MAX_FACES
    r = decompose(v, f)
    assert r.n_parts == c.n_parts
    assert rand_index_error(r.labels, np.repeat(c.labels, 4)) < 0.05


def test_distances_within_are_the_restricted_graph_s():
    # _distances_within searches only the faces near the seeds: the same distances (to the
    # bit) as the search of the whole graph restricted to the nodes, infinite alike.
    c = make_creature(n_limbs=4, seed=3, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    _, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    m = len(centroid)
    rng = np.random.default_rng(0)
    scale = float(np.median(graph.weight))
    for trial in range(20):
        # Nodes in blobs (holes the searches must go round) or scattered faces.
        nodes = ((centroid @ rng.normal(size=3)) % 0.3 < 0.2) if trial % 2 else rng.random(m) < 0.9
        seeds = np.unique(rng.choice(np.flatnonzero(nodes), int(rng.integers(1, 30))))
        limit = scale * float(rng.choice([0.5, 3.0, 20.0, 1e9]))
        expected = csgraph.dijkstra(graph.restricted(nodes), directed=True, indices=seeds,
                                    min_only=True, limit=limit)
        got = boundary._distances_within(graph, nodes, seeds, limit)
        assert np.array_equal(got, expected)


def _whole_mesh_redraw(labels, edges, end_vertices, graph, cost, length, area, band_width,
                       tick=None, reach=None):
    """_redraw_chain the straightforward way: the band's search on the two labels'
    restricted graph, the components of all their faces less the path and the borders."""
    from pcaseg_addon.core.boundary import (CHAIN_BAND, INWARD_SHARE, MAX_CHAIN_MOVE,
                                            OUTWARD_SHARE, _edges_along, _renumbered)
    fa, fb = graph.face_a, graph.face_b
    low, high = sorted((labels[fa[edges[0]]], labels[fb[edges[0]]]))
    movable = (labels == low) | (labels == high)
    if reach is None:
        reach = CHAIN_BAND * band_width * length[edges].sum() / (2 * np.pi)
    share_low, share_high = (OUTWARD_SHARE, INWARD_SHARE) if low == 0 else (1.0, 1.0)
    dist = csgraph.dijkstra(graph.restricted(movable), directed=True,
                            indices=np.unique(np.r_[fa[edges], fb[edges]]), min_only=True,
                            limit=reach * max(share_low, share_high))
    band = movable & np.where(labels == low, dist <= reach * share_low, dist <= reach * share_high)
    inner = band[fa] & band[fb]
    ue = np.flatnonzero(inner)
    verts, ea, eb = _renumbered(graph.vertex_a[ue], graph.vertex_b[ue])
    nv = len(verts)
    where = np.searchsorted(verts, end_vertices)
    if np.any(where >= nv) or np.any(verts[np.minimum(where, nv - 1)] != end_vertices):
        return False
    w = cost[ue]
    path_graph = sp.csr_matrix((np.r_[w, w], (np.r_[ea, eb], np.r_[eb, ea])), shape=(nv, nv))
    d, pred = csgraph.dijkstra(path_graph, directed=True, indices=int(where[0]),
                               return_predecessors=True)
    if not np.isfinite(d[where[1]]):
        return False
    path = [int(where[1])]
    while path[-1] != where[0]:
        path.append(int(pred[path[-1]]))
    path = np.array(path)
    cut = (labels[fa] != labels[fb]) & ~inner
    cut[ue[_edges_along(ea, eb, path[:-1], path[1:], nv)]] = True
    _, comp = csgraph.connected_components(graph.restricted(movable, blocked=cut),
                                           directed=False)
    fixed = movable & ~band
    low_comp = np.bincount(comp[fixed & (labels == low)], minlength=comp.max() + 1) > 0
    high_comp = np.bincount(comp[fixed & (labels == high)], minlength=comp.max() + 1) > 0
    if np.any(low_comp & high_comp):
        return False
    new = labels.copy()
    new[band & low_comp[comp]] = low
    new[band & high_comp[comp]] = high
    smaller = min(area[labels == low].sum(), area[labels == high].sum())
    if area[new != labels].sum() > MAX_CHAIN_MOVE * smaller:
        return False
    labels[:] = new
    return True


@pytest.mark.parametrize("seed, n_limbs", [(0, 3), (0, 6), (1, 4)])
def test_an_open_border_is_redrawn_as_on_the_whole_mesh(seed, n_limbs, monkeypatch):
    # The chain's band, path and sides on its neighbourhood alone: the labels the whole
    # mesh's searches and components give (9-14 chains on each of these creatures at
    # depth 2; on 0/3 and 0/6 some are kept as they were).
    redraw = boundary._redraw_chain
    outcomes = []

    def checked_redraw(labels, *args, **kwargs):
        expected = labels.copy()
        done = _whole_mesh_redraw(expected, *args, **kwargs)
        got = redraw(labels, *args, **kwargs)
        assert got == done and np.array_equal(labels, expected)
        outcomes.append(got)
        return got

    monkeypatch.setattr(boundary, "_redraw_chain", checked_redraw)
    c = make_creature(n_limbs=n_limbs, seed=seed, resolution=16)
    decompose(c.vertices, c.faces, depth=2, cores=1)
    assert outcomes
