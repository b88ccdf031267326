"""Mirror planes from the mesh's own principal axes, mirrored parts cut alike, and the
mirror-symmetric versions of meshes the benchmark builds."""

import numpy as np
import pytest

from bench.creatures import hard_creature
from bench.metrics import mirror_consistency
from bench.mirror import mirror_half, mirror_of_faces
from pcaseg_addon.core.mesh import face_geometry, prepare_mesh
from pcaseg_addon.core.symmetry import find_mirror_plane, symmetrise_parts


def geometry(vertices, faces):
    mesh, _ = prepare_mesh(vertices, faces)
    area, centroid, _ = face_geometry(mesh)
    return area, centroid


@pytest.mark.parametrize("index", [0, 1, 2, 3, 7, 11])  # 3, 7 and 11 are not symmetric
def test_the_plane_is_found_on_symmetric_creatures_only(index):
    c = hard_creature(index)
    plane, mirror = find_mirror_plane(*geometry(c.vertices, c.faces)[::-1])
    assert (plane is not None) == c.symmetric
    if c.symmetric:
        assert abs(abs(plane[:3] @ c.mirror_plane[:3]) - 1) < 1e-3
        assert mirror_consistency(c.labels, geometry(c.vertices, c.faces)[0], mirror) > 0.97


@pytest.mark.parametrize("index", [0, 2, 3, 7, 12])
def test_ranking_the_planes_on_a_sample_gives_what_looking_all_up_gives(index, monkeypatch):
    from pcaseg_addon.core import symmetry

    c = hard_creature(index)
    area, centroid = geometry(c.vertices, c.faces)
    plane, mirror = find_mirror_plane(centroid, area)
    monkeypatch.setattr(symmetry, "SAMPLE_FACES", len(centroid))  # every face, no shortcut
    monkeypatch.setattr(symmetry, "SAMPLE_MARGIN", np.inf)
    full_plane, full_mirror = find_mirror_plane(centroid, area)
    assert (plane is None) == (full_plane is None)
    if plane is not None:
        assert np.array_equal(plane, full_plane) and np.array_equal(mirror, full_mirror)


def strip(n=40):
    """A flat strip of 2n triangles, mirror-symmetric about x = n / 2, and its mirror map."""
    x = np.arange(n + 1, dtype=float)
    vertices = np.c_[np.r_[x, x], np.r_[np.zeros(n + 1), np.ones(n + 1)], np.zeros(2 * n + 2)]
    i = np.arange(n)
    faces = np.r_[np.c_[i, i + 1, i + n + 2], np.c_[i, i + n + 2, i + n + 1]]
    return vertices, faces


def test_the_larger_side_of_a_pair_is_mirrored_onto_the_other():
    vertices, faces = strip()
    area, centroid = geometry(vertices, faces)
    x = centroid[:, 0]
    labels = np.zeros(len(faces), np.int64)
    labels[x < 8] = 1  # whole on the left
    labels[x > 37] = 2  # only its tip on the right
    plane = np.array([1.0, 0, 0, 20.0])
    mirror = mirror_of_faces(vertices, faces, plane)
    out = symmetrise_parts(labels, area, mirror)
    assert np.array_equal(out == 2, x > 32) and np.array_equal(out == 1, labels == 1)
    assert mirror_consistency(out, area, mirror) == 1.0


def test_two_sides_as_large_as_each_other_keep_what_both_have():
    vertices, faces = strip()
    area, centroid = geometry(vertices, faces)
    x = centroid[:, 0]
    labels = np.zeros(len(faces), np.int64)
    labels[(x > 1) & (x < 10)] = 1  # the left one spilled inwards,
    labels[x > 31] = 2  # the right one as far out as it goes
    mirror = mirror_of_faces(vertices, faces, np.array([1.0, 0, 0, 20.0]))
    out = symmetrise_parts(labels, area, mirror)
    assert np.array_equal(out == 1, (x > 1) & (x < 9)) and np.array_equal(out == 2, (x > 31) & (x < 39))


def test_a_part_found_on_one_side_only_gets_a_twin():
    vertices, faces = strip()
    area, centroid = geometry(vertices, faces)
    labels = (centroid[:, 0] < 5).astype(np.int64)
    out = symmetrise_parts(labels, area, mirror_of_faces(vertices, faces, np.array([1.0, 0, 0, 20.0])))
    assert out.max() == 2 and np.array_equal(out == 2, centroid[:, 0] > 35)


def test_mirror_half_is_one_closed_symmetric_surface():
    c = hard_creature(3)  # not symmetric itself
    plane = np.r_[np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0][:, 0], 0.1]
    vertices, faces = mirror_half(c.vertices, c.faces, plane)
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, uses = np.unique(edges, axis=0, return_counts=True)
    assert np.all(uses == 2) and len(vertices) - len(unique) + len(faces) == 2
    area, centroid = geometry(vertices, faces)
    found, _ = find_mirror_plane(centroid, area)
    assert found is not None and abs(abs(found[:3] @ plane[:3]) - 1) < 1e-3


@pytest.mark.shared_data
@pytest.mark.parametrize("model_id,least", [(382, 0.99), (1, 0.99)])
def test_mirror_symmetrised_psb_models_are_cut_alike(shared_data, model_id, least):
    """bench.mirror measured 0.977-1.000 on the 12 Human/Fourleg/Armadillo models (horse
    382: 0.869 without the symmetry step, 1.000 with it)."""
    from bench.mirror import best_plane
    from pcaseg_addon.core import decompose
    from bench.meshes import read_mesh

    vertices, faces = read_mesh(shared_data / "psb" / "off" / f"{model_id}.off")
    plane = best_plane(vertices, faces)
    vertices, faces = mirror_half(vertices, faces, plane)
    result = decompose(vertices, faces)
    assert mirror_consistency(result.labels, result.face_area, mirror_of_faces(vertices, faces, plane)) >= least


def test_the_parameter_table_uses_the_measured_tolerance():
    from pcaseg_addon.core.symmetry import MIRROR_TOLERANCE
    from pcaseg_addon.parameters import PRESETS

    assert PRESETS["default"]["mirror_tolerance"] == MIRROR_TOLERANCE
    assert PRESETS["paper"]["mirror_tolerance"] == 0 and PRESETS["paper"]["body_test"] == 0
