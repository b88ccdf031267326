"""The decomposition pipeline on arrays: API, the paper's Table 2, protrusion accuracy,
synthetic creatures, invariances."""

import numpy as np
import pytest

from pcaseg_addon.core import PRESETS, MeshError, decompose, protrusion
from bench.creatures import make_creature
from pcaseg_addon.core.dual_graph import build_dual_graph
from pcaseg_addon.core.mesh import face_geometry, prepare_mesh
from pcaseg_addon.psb_io import read_off
from bench.metrics import rand_index_error


@pytest.fixture(scope="module")
def creature():
    c = make_creature(n_limbs=4, seed=3, resolution=32)
    return c, decompose(c.vertices, c.faces)


def test_result_fields(creature):
    c, r = creature
    m = len(c.faces)
    assert r.labels.shape == (m,) and r.labels.dtype.kind == "i"
    assert r.labels.min() == 0 and r.labels.max() == r.n_parts
    assert r.protrusion.shape == (m,) and 0 <= r.protrusion.min() and r.protrusion.max() <= 1
    assert r.c1.shape == (m,) and np.allclose(r.c1, r.projection[:, 0])
    evr = r.explained_variance_ratio
    assert evr.shape == (4,) and np.all(np.diff(evr) <= 1e-12) and abs(evr.sum() - 1) < 1e-9
    assert set(r.stage_seconds) == {"smoothing", "dual_graph", "protrusion", "pca",
                                    "labelling", "boolean", "boundary", "tree"}
    assert [p["label"] for p in r.parts] == list(range(r.n_parts + 1))
    assert r.parts[0]["name"] == "Body" and r.parts[1]["name"] == "Part 1"
    assert sum(p["n_faces"] for p in r.parts) == m
    part_areas = [p["area"] for p in r.parts[1:]]
    assert part_areas == sorted(part_areas, reverse=True)  # numbered by decreasing size


def test_same_input_same_output(creature):
    c, r = creature
    again = decompose(c.vertices, c.faces)
    assert np.array_equal(r.labels, again.labels)
    assert np.array_equal(r.protrusion, again.protrusion)


def test_input_arrays_are_not_modified():
    c = make_creature(n_limbs=3, seed=1, resolution=28)
    v, f = c.vertices.copy(), c.faces.copy()
    decompose(c.vertices, c.faces, iterations=50)
    assert np.array_equal(v, c.vertices) and np.array_equal(f, c.faces)


def test_protrusion_loads_positively_on_the_first_component(creature):
    _, r = creature
    assert r.principal_axes[3, 0] > 0
    assert np.corrcoef(r.c1, r.protrusion)[0, 1] > 0


# Table 2 of the paper: cumulative explained variance (%) of PC1, PC1+2, PC1+2+3.
TABLE_2 = {1: (44.9424, 70.4799, 93.2395), 1 / 2: (57.5293, 82.7140, 95.8670),
           1 / 3: (74.9708, 89.8334, 97.5543), 1 / 4: (84.1252, 93.5540, 98.4462)}


@pytest.mark.shared_data
@pytest.mark.parametrize("lam", list(TABLE_2), ids=["1", "1/2", "1/3", "1/4"])
def test_table_2_of_the_paper_on_the_dinopet(shared_file, lam):
    v, f = read_off(shared_file("paper/dinopet.off"))
    r = decompose(v, f, lam=lam, preset="paper")
    cumulative = np.cumsum(r.explained_variance_ratio)[:3] * 100
    assert np.all(np.abs(cumulative - TABLE_2[lam]) <= 2.0), (cumulative, TABLE_2[lam])


def max_relative_protrusion_error(vertices, faces):
    """Largest relative gap between sampled mu (default base patches) and the exact sum."""
    mesh, _ = prepare_mesh(vertices, faces)
    area, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    exact = protrusion.exact_mu(graph.matrix, area)
    approx = protrusion.protrusion_mu(graph.matrix, area, centroid)
    return np.max(np.abs(approx - exact) / exact)


@pytest.mark.shared_data
def test_sampled_protrusion_is_within_one_percent_of_the_exact_sum(shared_file):
    assert max_relative_protrusion_error(*read_off(shared_file("paper/dinopet.off"))) <= 0.01


def test_sampled_protrusion_on_a_creature_is_within_one_percent():
    c = make_creature(n_limbs=5, seed=0, resolution=24)
    assert max_relative_protrusion_error(c.vertices, c.faces) <= 0.01


def test_twenty_synthetic_creatures():
    errors, right_count = [], 0
    for seed in range(20):
        c = make_creature(n_limbs=2 + seed % 7, seed=seed)
        r = decompose(c.vertices, c.faces)
        errors.append(rand_index_error(r.labels, c.labels))
        right_count += r.n_parts == c.n_parts
    assert np.mean(errors) <= 0.05, errors
    assert right_count >= 18, right_count


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


@pytest.mark.parametrize("transform", ["translate", "scale", "rotate", "permute"])
def test_partition_is_invariant(creature, transform):
    c, r = creature
    v, f, face_order = c.vertices, c.faces, np.arange(len(c.faces))
    if transform == "translate":
        v = v + np.array([12.5, -3.0, 100.0])
    elif transform == "scale":
        v = v * 37.0
    elif transform == "rotate":
        v = v @ _rotation(7).T
    else:
        rng = np.random.default_rng(5)
        vertex_order = rng.permutation(len(v))
        face_order = rng.permutation(len(f))
        new_index = np.empty(len(v), np.int64)
        new_index[vertex_order] = np.arange(len(v))
        v = v[vertex_order]
        f = np.roll(new_index[f[face_order]], 1, axis=1)  # also rotate the corners
    moved = decompose(v, f)
    assert moved.n_parts == r.n_parts
    assert rand_index_error(moved.labels, r.labels[face_order]) < 1e-9


def test_faces_as_a_list_of_polygons_equal_the_array_form():
    c = make_creature(n_limbs=3, seed=2, resolution=28)
    r_array = decompose(c.vertices, c.faces)
    r_list = decompose(c.vertices, [list(t) for t in c.faces])
    assert np.array_equal(r_array.labels, r_list.labels)


def test_quads_and_triangles_mixed():
    # A box of 6 quads with a long spike of triangles on top.
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1], [0.5, 0.5, 4.0]], float)
    faces = [[0, 3, 2, 1], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7],
             [4, 5, 8], [5, 6, 8], [6, 7, 8], [7, 4, 8]]
    r = decompose(v, faces, iterations=0)
    assert r.labels.shape == (9,) and np.isfinite(r.protrusion).all()
    assert r.protrusion[5:].min() > r.protrusion[0]  # the spike protrudes more than the base


def test_ngon_area_and_centroid():
    square = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0], [1, 2, 0]], float)
    mesh, _ = prepare_mesh(square, [[0, 1, 2, 4, 3]])
    area, centroid, normal = face_geometry(mesh)
    assert area[0] == pytest.approx(3.0)  # 2x1 rectangle + triangle of area 1
    assert centroid[0] == pytest.approx([1.0, 1.0 * (2 * 0.5 + 1 * (1 + 1 / 3)) / 3, 0.0])
    assert normal[0] == pytest.approx([0, 0, 1])


def test_presets_and_unknown_options():
    assert {"default", "paper"} <= set(PRESETS)
    c = make_creature(n_limbs=2, seed=7, resolution=24)
    with pytest.raises(MeshError, match="preset"):
        decompose(c.vertices, c.faces, preset="nope")
    with pytest.raises(TypeError):
        decompose(c.vertices, c.faces, colour="red")


def test_progress_moves_evenly_and_ends_at_one():
    """Each stage's share of the bar follows its expected work: no stage jumps the bar."""
    c = make_creature(4, seed=1, resolution=16)
    for iterations in (0, 100, 4000):
        seen = []
        decompose(c.vertices, c.faces, iterations=iterations,
                  progress=lambda f, stage: seen.append(f) or True)
        steps = np.diff(seen)
        assert (steps >= -1e-12).all() and seen[-1] == 1.0, iterations
        assert steps.max() <= 0.15, (iterations, steps.max())


def test_the_clean_up_fills_its_share_of_the_bar():
    """The clean-up reports over the whole share expected_work gives it (the convex test's
    result once overwrote the piece's share, and the clean-up filled half of it)."""
    from pcaseg_addon.core.pipeline import expected_work

    c = make_creature(4, seed=1, resolution=16)
    seen = []
    r = decompose(c.vertices, c.faces, progress=lambda f, stage: seen.append((f, stage)))
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    expected = expected_work(len(mesh.vertices), mesh.n_faces, r.parameters["iterations"],
                             r.parameters["n_base"], True, r.parameters["depth"])["boundary"]
    cleaning = [f for f, stage in seen if stage == "boundary"]
    assert max(cleaning) - min(cleaning) == pytest.approx(expected, rel=0.05)


def test_expected_work_follows_the_iterations_faces_and_patches():
    from pcaseg_addon.core.pipeline import expected_work

    feline = dict(n_vertices=49864, n_faces=99732, n_base=128, boundary_cleanup=True)
    default, long = expected_work(iterations=100, **feline), expected_work(iterations=4000, **feline)
    assert sum(default.values()) == pytest.approx(1.0)
    assert default["smoothing"] < 0.1 < default["protrusion"]
    assert long["smoothing"] > 0.7
    assert expected_work(iterations=100, **dict(feline, boundary_cleanup=False))["boundary"] == 0


def test_protrusion_on_the_patch_graph_reports_while_building_it():
    c = make_creature(4, seed=1, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    area, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    seen = []
    protrusion.protrusion_mu(graph.matrix, area, centroid, 32, progress=seen.append,
                             fine_max_faces=100)
    steps = np.diff([0.0] + seen)
    assert (steps >= 0).all() and seen[-1] == pytest.approx(1.0)
    assert len([f for f in seen if 0 < f < 0.5]) >= 2  # the grids report before the sampling


def test_the_largest_least_protruding_piece_is_the_body():
    from pcaseg_addon.core.pipeline import keep_the_body

    # The "body" (label 0) is a small tip; part 1 is large and protrudes least: they swap.
    labels = np.array([0, 0, 1, 1, 1, 1, 2])
    area = np.ones(7)
    p = np.array([0.9, 0.8, 0.1, 0.2, 0.1, 0.2, 1.0])
    assert keep_the_body(labels, area, p).tolist() == [1, 1, 0, 0, 0, 0, 2]
    # A large part that protrudes more than the body (a long tail) stays a part.
    assert keep_the_body(labels, area, 1.0 - p).tolist() == labels.tolist()


def test_a_seam_left_between_two_regions_is_no_body():
    from pcaseg_addon.core.pipeline import keep_the_body

    # Label 0 is a seam of one face between a trunk (1) and a head (2), and protrudes
    # least: the trunk, clearly the less protruding of the two, becomes the body.
    labels = np.array([1, 1, 1, 1, 1, 0, 2, 2, 2, 2])
    area = np.r_[np.ones(5), 0.05, np.ones(4)]
    p = np.array([0.3, 0.3, 0.3, 0.3, 0.3, 0.0, 0.7, 0.7, 0.7, 0.7])
    assert keep_the_body(labels, area, p).tolist() == [0] * 6 + [1] * 4
    # Two halves alike (a pair of glasses' lenses): the seam stays the body.
    p[6:] = 0.32
    assert keep_the_body(labels, area, p).tolist() == labels.tolist()
    # A small "body" that protrudes more than the trunk is a head (the bunny's), no seam:
    # it swaps with the trunk.
    p = np.array([0.2, 0.2, 0.2, 0.2, 0.2, 0.5, 0.7, 0.7, 0.7, 0.7])
    assert keep_the_body(labels, area, p).tolist() == [0] * 5 + [1] + [2] * 4


@pytest.mark.parametrize("ticking", [False, True])
def test_a_piece_s_subgraph_is_the_one_built_from_its_edges(ticking, monkeypatch):
    # _subgraph renumbers a piece's faces and builds its matrix in linear passes (the
    # edges keep their order): the arrays csr_matrix builds from the kept dual edges.
    import scipy.sparse as sp

    from pcaseg_addon.core import cores, pipeline

    if ticking:  # its gathers in slices, here small ones
        monkeypatch.setattr(cores, "SLICE_ROWS", 101)
    c = make_creature(n_limbs=3, seed=2, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    _, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    m = mesh.n_faces
    idx = np.flatnonzero(centroid[:, 0] > np.median(centroid[:, 0]))
    ticks = []
    got = pipeline._subgraph(graph, idx, m, (lambda: ticks.append(1)) if ticking else None)
    new = np.full(m, -1)
    new[idx] = np.arange(len(idx))
    keep = (new[graph.face_a] >= 0) & (new[graph.face_b] >= 0)
    fa, fb, w = new[graph.face_a[keep]], new[graph.face_b[keep]], graph.weight[keep]
    k = len(idx)
    expected = sp.csr_matrix((np.r_[w, w], (np.r_[fa, fb], np.r_[fb, fa])), shape=(k, k))
    assert bool(ticks) == ticking
    for a, b in ((got.face_a, fa), (got.face_b, fb), (got.weight, w),
                 (got.vertex_a, graph.vertex_a[keep]), (got.vertex_b, graph.vertex_b[keep]),
                 (got.consistent, graph.consistent[keep]),
                 (got.matrix.indptr, expected.indptr), (got.matrix.indices, expected.indices),
                 (got.matrix.data, expected.data)):
        assert a.dtype == b.dtype and np.array_equal(a, b)
