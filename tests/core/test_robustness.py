"""Meshes no paper considers: every one gets a sensible result or one clear MeshError."""

import os

import numpy as np
import pytest

from pcaseg_addon.core import MeshError, decompose
from bench.creatures import make_creature

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def grid(n=12, z=None):
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    v = np.c_[x.ravel(), y.ravel(), np.zeros(n * n) if z is None else z(x, y).ravel()]
    i = np.arange(n * n).reshape(n, n)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(), i[1:, :-1].ravel()
    return v, np.r_[np.c_[a, b, c], np.c_[a, c, d]]


def icosphere(subdivisions=3):
    t = (1 + 5 ** 0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])
    for _ in range(subdivisions):
        edges = np.sort(np.r_[f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], axis=1)
        uniq, inv = np.unique(edges, axis=0, return_inverse=True)
        mid = len(v) + np.asarray(inv).reshape(3, -1).T
        v = np.r_[v, (v[uniq[:, 0]] + v[uniq[:, 1]]) / 2]
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.r_[np.c_[a, ab, ca], np.c_[b, bc, ab], np.c_[c, ca, bc], np.c_[ab, bc, ca]]
    return v / np.linalg.norm(v, axis=1, keepdims=True), f


@pytest.fixture(scope="module")
def creature():
    return make_creature(n_limbs=4, seed=1, resolution=28)


def check_valid(result, n_faces):
    assert result.labels.shape == (n_faces,)
    assert result.labels.min() >= 0 and result.labels.max() == result.n_parts
    assert np.isfinite(result.protrusion).all() and np.isfinite(result.c1).all()
    assert np.isfinite(result.explained_variance_ratio).all()


@pytest.mark.parametrize("vertices, faces, message", [
    (np.zeros((0, 3)), np.zeros((0, 3), int), "no faces"),
    (np.random.default_rng(0).random((5, 3)), np.zeros((0, 3), int), "no faces"),
    (np.zeros((3, 3)), [[0, 0, 0]], "degenerate"),
    (np.zeros((3, 2)), [[0, 1, 2]], "shape"),
    (np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]]), [[0, 1, 2]], "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [np.inf, 1, 0]]), [[0, 1, 2]], "infinite"),
    (np.eye(3), [[0, 1, 7]], "do not exist"),
    (np.eye(3), [[0, 1, -1]], "do not exist"),
    (np.eye(3), [[0, 1.5, 2]], "whole numbers"),
    (np.eye(3), [["a", "b", "c"]], "whole numbers"),
])
def test_bad_input_raises_one_clear_message(vertices, faces, message):
    with pytest.raises(MeshError, match=message):
        decompose(vertices, faces)


def test_meshes_error_is_a_value_error():
    assert issubclass(MeshError, ValueError)


def test_single_face_is_all_body():
    r = decompose(np.eye(3), [[0, 1, 2]])
    check_valid(r, 1)
    assert r.n_parts == 0


def test_loose_vertices_are_ignored_and_reported(creature):
    v = np.r_[creature.vertices, [[50.0, 50, 50], [-9, 0, 0]]]
    r = decompose(v, creature.faces)
    plain = decompose(creature.vertices, creature.faces)
    assert np.array_equal(r.labels, plain.labels)
    assert any("2 loose vertices" in m for m in r.messages)


def test_triangle_soup_is_welded_for_the_analysis(creature):
    soup_v = creature.vertices[creature.faces].reshape(-1, 3)
    soup_f = np.arange(len(soup_v)).reshape(-1, 3)
    r = decompose(soup_v, soup_f)
    plain = decompose(creature.vertices, creature.faces)
    assert np.array_equal(r.labels, plain.labels)
    assert any("welded" in m for m in r.messages)


def test_tiny_floating_pieces_are_not_parts(creature):
    v, f = creature.vertices, creature.faces
    eye_v, eye_f = icosphere(1)
    pieces_v = [v]
    pieces_f = [f]
    for k, centre in enumerate([[0.3, 0.2, 1.1], [-0.3, 0.2, 1.1]]):
        pieces_f.append(eye_f + sum(len(p) for p in pieces_v))
        pieces_v.append(eye_v * 0.05 + centre)
    r = decompose(np.vstack(pieces_v), np.vstack(pieces_f))
    plain = decompose(v, f)
    assert r.n_parts == plain.n_parts
    assert np.array_equal(r.labels[: len(f)], plain.labels)
    assert any("3 separate pieces" in m and "small" in m for m in r.messages)


def test_two_large_pieces_are_each_decomposed(creature):
    v, f = creature.vertices, creature.faces
    r = decompose(np.r_[v, v + [10, 0, 0]], np.r_[f, f + len(v)])
    plain = decompose(v, f)
    check_valid(r, 2 * len(f))
    assert r.n_parts == 2 * plain.n_parts
    assert any("decomposed each on its own" in m for m in r.messages)


def test_non_manifold_edges_and_holes(creature):
    v, f = creature.vertices, creature.faces
    # A fin glued on one edge (non-manifold) and 30 faces removed (a hole).
    a, b = f[0, 0], f[0, 1]
    fin_v = np.r_[v, [v[a] + [0, 0, 0.3]]]
    fin_f = np.r_[f[:1], f[31:], [[a, b, len(v)]]]
    r = decompose(fin_v, fin_f)
    check_valid(r, len(fin_f))
    assert any("non-manifold" in m for m in r.messages)
    assert any("open" in m for m in r.messages)


def test_flipped_normals_do_not_change_the_parts(creature):
    v, f = creature.vertices, creature.faces.copy()
    f[::3] = f[::3, ::-1]
    r = decompose(v, f)
    plain = decompose(creature.vertices, creature.faces)
    assert r.n_parts == plain.n_parts


def test_zero_area_and_repeated_index_faces(creature):
    v, f = creature.vertices, creature.faces
    extra = np.array([[f[0, 0], f[0, 0], f[0, 1]], [f[5, 0], f[5, 0], f[5, 0]]])
    r = decompose(v, np.r_[f, extra])
    check_valid(r, len(f) + 2)
    assert any("fewer than 3 distinct" in m for m in r.messages)
    # Zero-area sliver: three distinct but collinear vertices.
    line_v = np.r_[v, [[5, 5, 5], [6, 6, 6], [7, 7, 7]]]
    r2 = decompose(line_v, np.r_[f, [[len(v), len(v) + 1, len(v) + 2]]])
    check_valid(r2, len(f) + 1)


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_huge_and_tiny_coordinates(creature, scale):
    r = decompose(creature.vertices * scale, creature.faces)
    plain = decompose(creature.vertices, creature.faces)
    assert np.array_equal(r.labels, plain.labels)


def uv_sphere(segments=32, rings=16):
    """Blender's UV sphere: a pole at each end, rings - 1 rings of quads between fans."""
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.outer(np.sin(theta), np.cos(phi)), np.outer(np.sin(theta), np.sin(phi)),
                     np.outer(np.cos(theta), np.ones(segments))], -1).reshape(-1, 3)
    v = np.r_[[[0, 0, 1]], ring, [[0, 0, -1]]]
    a = np.arange(segments)
    b = (a + 1) % segments
    first, last = 1, 1 + (rings - 2) * segments
    fans = [[0, first + j, first + i] for i, j in zip(a, b)] + \
           [[len(v) - 1, last + i, last + j] for i, j in zip(a, b)]
    quads = [[r + j, r + i, r + segments + i, r + segments + j]
             for r in range(1, last, segments) for i, j in zip(a, b)]
    return v, fans + quads


@pytest.mark.parametrize("segments, rings", [(16, 8), (32, 16), (64, 32), (128, 64)])
@pytest.mark.parametrize("triangulated", [False, True])
def test_uv_spheres_are_all_body_whatever_the_noise(segments, rings, triangulated):
    """The protrusion varies over a UV sphere by its dual graph's error alone (38% at
    16x8 quads); noise of 1e-6, one CPU's rounding against another's, once made a 32x16
    sphere now a cap and now none."""
    v, f = uv_sphere(segments, rings)
    if triangulated:
        f = [g for q in f for g in ([q] if len(q) == 3 else [q[:3], [q[0], q[2], q[3]]])]
    rng = np.random.default_rng(segments)
    for noise in (0.0, 1e-6, 1e-6):
        r = decompose(v + rng.normal(0, noise, v.shape), f, depth=1)
        assert r.n_parts == 0, (noise, np.bincount(r.labels))
        assert any("main body" in m for m in r.messages)


def test_a_convex_blob_with_a_cap_is_one_body_a_bump_on_it_is_not():
    v, f = uv_sphere(64, 32)
    squashed = v * [1.0, 0.8, 0.6]
    r = decompose(squashed, f, depth=1)
    assert r.n_parts == 0 and any("convex" in m for m in r.messages)
    # A thumb on the same blob makes it concave where it joins: a part.
    bump = np.exp(-((v - [1, 0, 0]) ** 2).sum(1) / 0.02)
    r = decompose(squashed * (1 + 1.2 * bump[:, None]), f, depth=1)
    assert r.n_parts == 1


def test_flat_mesh():
    v, f = grid(16)
    r = decompose(v, f)
    check_valid(r, len(f))


@pytest.mark.parametrize("shape", ["sphere", "cube"])
def test_symmetric_meshes_are_all_body(shape):
    if shape == "sphere":
        v, f = icosphere(3)
    else:
        v, f = icosphere(3)
        v = v / np.abs(v).max(axis=1, keepdims=True)  # project onto the cube
    r = decompose(v, f)
    check_valid(r, len(f))
    assert r.n_parts == 0
    assert any("main body" in m for m in r.messages)


@pytest.mark.parametrize("kwargs", [
    dict(delta=0), dict(delta=1), dict(iterations=0), dict(iterations=10000),
    dict(lam=0), dict(lam=1), dict(n_base=10 ** 6), dict(n_base=1), dict(persistence=0),
    dict(persistence=1), dict(boundary_cleanup=False),
])
def test_parameters_at_their_limits(creature, kwargs):
    check_valid(decompose(creature.vertices, creature.faces, **kwargs), len(creature.faces))


@pytest.mark.parametrize("kwargs, message", [
    (dict(delta=-0.1), "delta"), (dict(delta=1.5), "delta"), (dict(iterations=-1), "iterations"),
    (dict(iterations=2.5), "iterations"), (dict(lam=2), "lambda"), (dict(lam=float("nan")), "lambda"),
    (dict(n_base=0), "Base Patches"), (dict(persistence=-1), "Part Filtering"),
    (dict(delta="x"), "number"), (dict(preset="x"), "Preset"), (dict(cut="x"), "cut"),
])
def test_parameters_beyond_their_limits(creature, kwargs, message):
    with pytest.raises(MeshError, match=message):
        decompose(creature.vertices, creature.faces, **kwargs)


# Property-based fuzzing: random small meshes of every awkward kind.
def _closed(rng):
    v, f = icosphere(int(rng.integers(0, 2)))
    return v * rng.uniform(0.1, 10, 3), f


def _soup(rng):
    n = int(rng.integers(1, 30))
    v = rng.normal(size=(3 * n, 3))
    return v, np.arange(3 * n).reshape(n, 3)


def _fan(rng):
    n = int(rng.integers(3, 20))
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = np.c_[np.cos(angle), np.sin(angle), rng.normal(scale=0.2, size=n)]
    v = np.r_[[[0, 0, 0]], v]
    return v, np.c_[np.zeros(n, int), 1 + np.arange(n), 1 + (np.arange(n) + 1) % n]


def _strip(rng):
    n = int(rng.integers(2, 30))
    x = np.arange(n, dtype=float)
    v = np.r_[np.c_[x, np.zeros(n), rng.normal(scale=0.1, size=n)], np.c_[x, np.ones(n), np.zeros(n)]]
    i = np.arange(n - 1)
    return v, np.r_[np.c_[i, i + 1, n + i], np.c_[i + 1, n + i + 1, n + i]]


def _polygons(rng):
    v, f = _closed(rng)
    faces = [list(t) for t in f]
    for _ in range(int(rng.integers(1, 5))):
        k = int(rng.integers(3, 8))
        faces.append(list(rng.integers(0, len(v), k)))
    return v, faces


GENERATORS = [_closed, _soup, _fan, _strip, _polygons]


def _random_mesh(seed):
    rng = np.random.default_rng(seed)
    parts = [GENERATORS[int(rng.integers(len(GENERATORS)))](rng) for _ in range(int(rng.integers(1, 4)))]
    vs, fs, offset = [], [], 0
    for v, f in parts:
        v = v + rng.normal(scale=3, size=3)
        vs.append(v)
        fs.extend([list(np.asarray(p) + offset) for p in f])
        offset += len(v)
    v = np.vstack(vs)
    if rng.random() < 0.2:  # degenerate faces
        fs.append([0, 0, min(1, len(v) - 1)])
    if rng.random() < 0.2:  # duplicated face and loose vertices
        fs.append(list(fs[0]))
        v = np.r_[v, rng.normal(size=(3, 3))]
    if rng.random() < 0.1:  # everything collapsed to one point
        v = np.zeros_like(v)
    return v, fs


FUZZ_EXAMPLES = int(os.environ.get("PCASEG_FUZZ_EXAMPLES", "1000"))


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
          suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 2 ** 32 - 1), iterations=st.sampled_from([0, 1, 10]),
       lam=st.sampled_from([0.0, 1 / 3, 1.0]))
def test_fuzz_random_small_meshes(seed, iterations, lam):
    v, f = _random_mesh(seed)
    try:
        r = decompose(v, f, iterations=iterations, lam=lam, n_base=16)
    except MeshError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    check_valid(r, len(f))


def test_flat_corner_array_with_face_sizes_equals_polygon_lists():
    v, f = icosphere(2)
    polys = [list(t) for t in f[:-2]] + [[f[-2, 0], f[-2, 1], f[-2, 2], f[-2, 0]]] + [list(f[-1])]
    sizes = np.array([len(p) for p in polys])
    flat = np.concatenate(polys)
    a = decompose(v, polys, iterations=10)
    b = decompose(v, flat, face_sizes=sizes, iterations=10)
    assert np.array_equal(a.labels, b.labels)
    with pytest.raises(MeshError, match="add up"):
        decompose(v, flat, face_sizes=sizes[:-1])
    with pytest.raises(MeshError, match="no vertices"):
        decompose(v, flat, face_sizes=np.r_[sizes, 0])
