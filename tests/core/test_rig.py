"""core/rig.py on the articulated creatures' ground-truth trees: bones at the joints,
.L/.R pairs from the mesh's symmetry, skin weights that sum to 1, blend smoothly and never
reach a part that is not the joint's parent or child (issue 13)."""

import numpy as np
import pytest

import functools

from bench import creatures
from pcaseg_addon.core import MeshError
from pcaseg_addon.core.mesh import PolygonMesh, unique_edges
from pcaseg_addon.core.rig import build_rig

CREATURES = (0, 1, 2, 3, 4, 5)
hard_creature = functools.lru_cache(maxsize=None)(creatures.hard_creature)


def gt_rig(c, **kw):
    names = [f"{n} {j}" for j, n in enumerate(c.leaf_names)]
    return build_rig(c.vertices, c.faces, c.leaf_labels, c.leaf_parent, joints=c.joints[1:],
                     names=names, **kw)


@pytest.fixture(scope="module", params=CREATURES)
def rigged(request):
    c = hard_creature(request.param)
    return c, gt_rig(c)


def neighbours(parent):
    """(n, n) True where a bone may weigh a vertex of a node: itself, parent, children."""
    n = len(parent)
    ok = np.eye(n, dtype=bool)
    for k in range(1, n):
        ok[k, parent[k]] = ok[parent[k], k] = True
    return ok


def test_a_bone_per_node_with_its_head_at_the_joint(rigged):
    c, rig = rigged
    assert len(rig.names) == len(c.leaf_parent) == len(set(rig.names))
    assert (rig.parent == c.leaf_parent).all()
    assert np.allclose(rig.head[1:], c.joints[1:])
    assert (rig.length > 0).all()
    # A connected child starts where its parent ends.
    k = np.flatnonzero(rig.connected)
    assert np.allclose(rig.head[k], rig.tail[rig.parent[k]])
    # Rolls: unit Z axes perpendicular to the bones.
    y = (rig.tail - rig.head) / rig.length[:, None]
    assert np.allclose(np.linalg.norm(rig.z_axis, axis=1), 1)
    assert np.abs(np.sum(y * rig.z_axis, axis=1)).max() < 1e-9


def test_weights_sum_to_one_and_stay_in_the_joints_parts(rigged):
    c, rig = rigged
    w = rig.weights
    assert np.abs(w.sum(axis=1) - 1).max() < 1e-9
    assert (w >= 0).all()
    ok = neighbours(c.leaf_parent)
    node = rig.vertex_node
    for bone in range(w.shape[1]):
        reached = np.unique(node[w[:, bone] > 0])
        assert ok[bone, reached].all(), (bone, reached)
    # Deep inside its own part a vertex belongs wholly to its bone.
    assert (w[np.arange(len(node)), node] == 1).mean() > 0.5


def test_weights_change_smoothly_across_a_blend_zone(rigged):
    c, rig = rigged
    edges = unique_edges(PolygonMesh(c.vertices, c.faces.ravel(), np.arange(len(c.faces) + 1) * 3))
    change = np.abs(rig.weights[edges[:, 0]] - rig.weights[edges[:, 1]]).max(axis=1)
    blending = change > 0
    # smoothstep's slope is at most 1.5 / (2 h) per unit of geodesic distance, h the zone's
    # half-width: along an edge of length l a weight changes by 0.75 l / h at most, plus as
    # much again where it also fades towards another border (over 2 h). Measured over the
    # blend zones' edges: median 0.04-0.05, 99th percentile 0.20-0.38, the largest (0.6)
    # where two limbs touch.
    assert blending.sum() > 100
    assert np.median(change[blending]) <= 0.1
    assert np.quantile(change[blending], 0.99) <= 0.45


def test_mirrored_parts_get_left_and_right_names():
    for i in range(12):  # three in four of the hard creatures are mirror-symmetric
        c = hard_creature(i)
        rig = gt_rig(c)
        if not c.symmetric:
            assert not any(n.endswith((".L", ".R")) for n in rig.names)
            continue
        assert rig.mirror_plane is not None
        assert abs(abs(rig.mirror_plane[:3] @ c.mirror_plane[:3]) - 1) < 1e-3
        for a, b in c.mirror_pairs:  # level-1 parts: every node of one has its image
            for node in np.flatnonzero(c.leaf_part == a):
                image = rig.mirror_of[node]
                assert c.leaf_part[image] == b, (i, node)
                assert {rig.names[node][-2:], rig.names[image][-2:]} == {".L", ".R"}
                assert rig.names[node][:-2] == rig.names[image][:-2]
                # .L on the side the plane's normal points to.
                side = rig.head[node] @ rig.mirror_plane[:3] - rig.mirror_plane[3]
                assert rig.names[node].endswith(".L") == (side > 0)


def test_blend_width_narrows_and_widens_the_zone():
    c = hard_creature(2)
    narrow, wide = gt_rig(c, blend=0.25), gt_rig(c, blend=1.5)
    share = lambda r: ((r.weights > 0) & (r.weights < 1)).any(axis=1).mean()
    assert share(narrow) < share(wide)
    assert (narrow.blend_width <= wide.blend_width + 1e-12).all()


def test_joints_are_measured_when_not_given():
    c = hard_creature(1)
    rig = build_rig(c.vertices, c.faces, c.leaf_labels, c.leaf_parent)
    limb = np.linalg.norm(c.joints[1:] - rig.head[1:], axis=1) / rig.length[1:]
    assert np.median(limb) < 0.2  # the ring of the labels lies a little off the true joint
    assert rig.names[0] == "Body"


def test_bad_trees_say_why():
    c = hard_creature(0)
    with pytest.raises(MeshError, match="leaves"):
        build_rig(c.vertices, c.faces, c.leaf_labels[:-1], c.leaf_parent)
    with pytest.raises(MeshError, match="parent"):
        build_rig(c.vertices, c.faces, c.leaf_labels, np.r_[0, c.leaf_parent[1:]])
    with pytest.raises(MeshError, match="blend"):
        build_rig(c.vertices, c.faces, c.leaf_labels, c.leaf_parent, blend=0)
    loop = c.leaf_parent.copy()
    loop[1] = len(loop) - 1
    loop[-1] = 1
    with pytest.raises(MeshError):
        build_rig(c.vertices, c.faces, c.leaf_labels, loop)


def test_a_decomposed_tree_rigs_too():
    """The tree decompose(depth=2) finds, joints and all, goes straight in."""
    from pcaseg_addon.core import decompose

    c = hard_creature(1)
    r = decompose(c.vertices, c.faces, depth=2)
    rig = build_rig(c.vertices, c.faces, r.leaves, r.parent, r.joints, r.node_names)
    assert len(rig.names) == len(r.parent)
    assert np.allclose(rig.head[1:], [j.centre for j in r.joints])
    assert np.abs(rig.weights.sum(axis=1) - 1).max() < 1e-9
    ok = neighbours(r.parent)
    for bone in range(len(r.parent)):
        assert ok[bone, np.unique(rig.vertex_node[rig.weights[:, bone] > 0])].all()
    assert any(n.endswith(".L") for n in rig.names)


def test_the_parameter_tables_blend_width_is_the_cores():
    from pcaseg_addon import parameters
    from pcaseg_addon.core.rig import DEFAULT_BLEND

    assert parameters.BY_NAME["blend_width"].default == DEFAULT_BLEND
