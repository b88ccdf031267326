"""Which way is up for the previews (pcaseg_addon/view_axes.py), on meshes whose up is known."""

import numpy as np

from pcaseg_addon import view_axes
from shapes import cut_out, mannequin


def _y_up(v):
    return v[:, [0, 2, 1]] * [1, 1, -1]  # (x, y, z) Z up is (x, z, -y) Y up


def test_standing_figure_z_up_and_y_up():
    v, _ = mannequin()
    up, front, flat = view_axes.orientation(v)
    assert up.tolist() == [0, 0, 1] and front.tolist() == [0, -1, 0] and not flat
    up, front, flat = view_axes.orientation(_y_up(v))
    assert up.tolist() == [0, 1, 0] and front.tolist() == [0, 0, 1] and not flat
    # the four views of both are the same views in the figure's own frame
    rot = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)  # Z-up vector -> Y-up vector
    for (la, da, ua), (lb, db, ub) in zip(view_axes.views(v), view_axes.views(_y_up(v))):
        assert la == lb
        np.testing.assert_allclose(rot @ da, db, atol=1e-12)
        np.testing.assert_allclose(rot @ ua, ub, atol=1e-12)


def test_flat_mesh_is_seen_face_on():
    v, _ = cut_out()
    up, front, flat = view_axes.orientation(v)  # drawn in XY, Y up
    assert flat and up.tolist() == [0, 1, 0] and abs(front[2]) == 1
    standing = v[:, [0, 2, 1]]  # the same cut-out standing in the XZ plane
    up, front, flat = view_axes.orientation(standing)
    assert flat and up.tolist() == [0, 0, 1] and abs(front[1]) == 1
    labels = [label for label, _, _ in view_axes.views(v)]
    assert labels == ["front", "back", "3/4 left", "3/4 right"]
    for _, direction, _ in view_axes.views(v):  # each view sees the face, none its edge
        assert abs(direction @ [0, 0, 1]) / np.linalg.norm(direction) > 0.7


def test_degenerate_inputs_fall_back_to_z_up():
    for points in (np.zeros((0, 3)), np.zeros((5, 3)), np.array([[0, 0, 0], [1, 0, 0.0]])):
        up, front, flat = view_axes.orientation(points)
        assert up.tolist() == [0, 0, 1] and front.tolist() == [0, -1, 0] and not flat
    rng = np.random.default_rng(0)
    up, _, flat = view_axes.orientation(rng.normal(size=(500, 3)))  # a blob stands on nothing
    assert up.tolist() == [0, 0, 1] and not flat
