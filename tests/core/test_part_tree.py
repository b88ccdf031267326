"""The part tree: API, depth 1 unchanged, joints of tubes, the stopping rule."""

import numpy as np
import pytest

from pcaseg_addon.core import MeshError, decompose, limb_profile, part_tree, tree_surface
from bench.creatures import make_creature


def tube(radius, axis, around=24, cap=True):
    """A triangulated tube around the polyline `axis` ((n, 3)) with ring radii `radius`
    ((n,)), open at the first ring, closed by a fan at the last. Ring frames are carried
    along the axis (parallel transport), so bends do not twist the tube."""
    axis = np.asarray(axis, float)
    n = len(axis)
    tangent = np.gradient(axis, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    u = np.cross(tangent[0], [0.0, 0.0, 1.0] if abs(tangent[0][2]) < 0.9 else [1.0, 0, 0])
    u /= np.linalg.norm(u)
    frames = []
    for t in tangent:
        u = u - (u @ t) * t
        u /= np.linalg.norm(u)
        frames.append((u, np.cross(t, u)))
    angle = np.linspace(0, 2 * np.pi, around, endpoint=False)
    rings = np.stack([axis[i] + radius[i] * (np.cos(angle)[:, None] * frames[i][0]
                                             + np.sin(angle)[:, None] * frames[i][1])
                      for i in range(n)])
    vertices = rings.reshape(-1, 3)
    faces = []
    for i in range(n - 1):
        for j in range(around):
            a, b = i * around + j, i * around + (j + 1) % around
            faces += [[a, b, b + around], [a, b + around, a + around]]
    if cap:
        tip = len(vertices)
        vertices = np.vstack([vertices, axis[-1] + 0.5 * radius[-1] * tangent[-1]])
        last = (n - 1) * around
        faces += [[last + j, last + (j + 1) % around, tip] for j in range(around)]
    return vertices, np.array(faces)


def tree_of_tube(radius, axis, depth=2, base_rows=2, around=24, stem=False, digit=False):
    """build_tree on a tube whose first `base_rows` rings of faces are the 'body' (with
    `stem`, the level-1 part and the rest the body; with `digit`, the part a digit)."""
    from pcaseg_addon.core.dual_graph import build_dual_graph
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    vertices, faces = tube(radius, axis, around)
    mesh, _ = prepare_mesh(vertices, faces)
    area, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    labels = np.ones(len(faces), np.int64)
    labels[: 2 * around * base_rows] = 0
    if stem:
        labels = 1 - labels
    mid = 0.5 * (mesh.vertices[graph.vertex_a] + mesh.vertices[graph.vertex_b])
    length = np.linalg.norm(mesh.vertices[graph.vertex_a] - mesh.vertices[graph.vertex_b], axis=1)
    tree = part_tree.build_tree(labels, graph.face_a, graph.face_b, mid, length, centroid, area,
                                depth, lambda idx: np.zeros(len(idx), np.int64),
                                digits=[labels == 1] if digit else ())
    return tree, centroid


def straight_axis(length, n):
    return np.stack([np.zeros(n), np.zeros(n), np.linspace(0, length, n)], 1)


def bent_axis(first, second, degrees, n, bend_radius=0.12):
    """A straight piece of length `first` along z, a circular arc turning by `degrees`
    towards +x, then straight on: `second` long in all after the arc's middle."""
    turn = np.radians(degrees)
    arc = bend_radius * turn
    s = np.linspace(0, first + second, n)
    start, stop = first - arc / 2, first + arc / 2
    points = []
    for t in s:
        if t <= start:
            points.append([0.0, 0.0, t])
        elif t <= stop:
            a = (t - start) / bend_radius
            points.append([bend_radius * (1 - np.cos(a)), 0.0, start + bend_radius * np.sin(a)])
        else:
            end = np.array([bend_radius * (1 - np.cos(turn)), 0.0, start + bend_radius * np.sin(turn)])
            points.append(end + (t - stop) * np.array([np.sin(turn), 0.0, np.cos(turn)]))
    return np.array(points)


@pytest.fixture(scope="module")
def creature():
    c = make_creature(n_limbs=4, seed=3, resolution=32)
    return c, decompose(c.vertices, c.faces, depth=1), decompose(c.vertices, c.faces, depth=3)


def test_depth_one_is_level_one(creature):
    c, one, three = creature
    assert np.array_equal(one.leaves, one.labels)
    assert one.parent.tolist() == [-1] + [0] * one.n_parts
    assert one.level.tolist() == [0] + [1] * one.n_parts
    assert len(one.joints) == one.n_parts
    # Level 1 does not depend on the depth (but for hands, which this creature has not:
    # test_fingers_of_a_hand_hang_below_their_arm).
    assert np.array_equal(three.labels, one.labels)
    assert one.parameters["depth"] == 1 and three.parameters["depth"] == 3


def test_tree_fields(creature):
    c, _, r = creature
    n = len(r.parent)
    assert r.leaves.shape == (len(c.faces),) and r.leaves.min() >= 0 and r.leaves.max() < n
    assert r.parent[0] == -1 and np.all(r.parent[1:] >= 0) and np.all(r.parent[1:] < np.arange(1, n))
    assert np.all(r.level[1:] == r.level[r.parent[1:]] + 1) and r.level.max() <= 3
    assert len(r.joints) == n - 1
    for node, joint in enumerate(r.joints, start=1):
        assert joint.node == node and joint.parent == r.parent[node]
        assert joint["centre"].shape == (3,) and abs(np.linalg.norm(joint.normal) - 1) < 1e-9
        assert joint.radius > 0
    # Every node's faces lie inside its level-1 part.
    for node in range(1, n):
        top = node
        while r.parent[top] != 0:
            top = r.parent[top]
        inside = tree_surface.subtree_mask(r.leaves, r.parent, node)
        assert np.all(r.labels[inside] == top)
    names = r.node_names
    assert names[0] == "Body" and names[1] == "Part 1"
    assert all(names[k].startswith(names[r.parent[k]] + ".") for k in range(n) if r.level[k] >= 2)


def test_bad_depth_is_a_clear_message(creature):
    c, _, _ = creature
    for bad in (0, -1, 1.5, "two", float("nan")):
        with pytest.raises(MeshError, match="depth"):
            decompose(c.vertices, c.faces, depth=bad)


def test_straight_tube_stays_whole():
    n = 80
    tree, _ = tree_of_tube(np.full(n, 0.1), straight_axis(2.0, n), depth=3)
    assert len(tree.parent) == 2


def test_bent_tube_splits_at_the_bend():
    n = 90
    tree, centroid = tree_of_tube(np.full(n, 0.1), bent_axis(1.0, 0.8, 70, n), depth=2)
    assert len(tree.parent) == 3 and tree.parent[2] == 1
    joint = tree.joints[1]
    assert np.linalg.norm(joint.centre - [0, 0, 1.0]) < 0.08  # the bend at z = 1
    assert joint.normal @ [np.sin(np.radians(35)), 0, np.cos(np.radians(35))] > 0.9
    assert 0.07 < joint.radius < 0.13


def test_a_digit_is_not_cut_at_its_bend():
    # A finger bends at its knuckles without being cut there (group_hands' digits); a
    # narrowing still cuts it. (A tube bent by 70 degrees round 1.2 radii narrows on the
    # inside of the bend by more than NARROWING: a digit is cut there too.)
    n = 90
    axis = bent_axis(1.0, 0.8, 50, n)
    tree, _ = tree_of_tube(np.full(n, 0.1), axis, depth=2)
    assert [j.kind for j in tree.joints] == ["part", "bend"]
    tree, _ = tree_of_tube(np.full(n, 0.1), axis, depth=2, digit=True)
    assert len(tree.parent) == 2
    z = np.linspace(0, 1.1, 60)
    wrist = 0.12 - 0.05 * np.exp(-0.5 * ((z - 0.55) / 0.08) ** 2)
    tree, _ = tree_of_tube(wrist, straight_axis(1.1, 60), depth=2, digit=True)
    assert [j.kind for j in tree.joints] == ["part", "narrowing"]


def test_narrowing_splits_a_straight_tube():
    # (The wrist under LENGTH_RADII radii from the border along the dual graph, whose
    # paths over this tube's thin faces are about 1.5 times the length.)
    n = 60
    z = np.linspace(0, 1.1, n)
    radius = 0.12 - 0.05 * np.exp(-0.5 * ((z - 0.55) / 0.08) ** 2)  # a wrist at z = 0.55
    tree, _ = tree_of_tube(radius, straight_axis(1.1, n), depth=2)
    assert len(tree.parent) == 3 and tree.joints[1].kind == "narrowing"
    assert abs(tree.joints[1].centre[2] - 0.55) < 0.06


def test_long_straight_tube_is_cut_halfway_to_its_narrowing():
    """A straight arm ten radii long up to its wrist: the elbow halfway, then the wrist."""
    n = 100
    z = np.linspace(0, 2.0, n)
    radius = 0.12 - 0.05 * np.exp(-0.5 * ((z - 1.2) / 0.08) ** 2)  # a wrist at z = 1.2
    tree, _ = tree_of_tube(radius, straight_axis(2.0, n), depth=3)
    assert tree.parent.tolist() == [-1, 0, 1, 2]
    assert [j.kind for j in tree.joints[1:]] == ["length", "narrowing"]
    assert abs(tree.joints[1].centre[2] - 0.6) < 0.1
    assert abs(tree.joints[2].centre[2] - 1.2) < 0.06


def test_short_segments_split_at_both_bends():
    """Three pieces of 3-4 radii each (the reach of a bend is only what lies between
    its neighbouring corners of the centre line): both bends are found, in order."""
    n = 150
    first = bent_axis(0.45, 0.75, 50, n)  # a bend at z = 0.45 ...
    s = np.linalg.norm(np.diff(first, axis=0), axis=1).cumsum()
    k = int(np.searchsorted(s, 0.8))  # ... and another 0.35 further on, the other way
    direction = (first[-1] - first[k]) / np.linalg.norm(first[-1] - first[k])
    turn = np.radians(-50)
    rotated = np.array([[np.cos(turn), 0, np.sin(turn)], [0, 1, 0],
                        [-np.sin(turn), 0, np.cos(turn)]])
    axis = first.copy()
    axis[k:] = first[k] + (first[k:] - first[k]) @ rotated.T
    tree, _ = tree_of_tube(np.full(n, 0.1), axis, depth=3)
    assert len(tree.parent) == 4 and tree.parent.tolist() == [-1, 0, 1, 2]
    assert [j.kind for j in tree.joints[1:]] == ["bend", "bend"]
    assert np.linalg.norm(tree.joints[1].centre - axis[np.argmin(np.abs(axis[:, 2] - 0.45))]) < 0.08
    assert np.linalg.norm(tree.joints[2].centre - axis[k]) < 0.08


def test_neck_splits_where_the_head_widens():
    """A neck of constant width and a head 2.5 times as wide: no narrowing (nothing wider
    before the neck), a widening where the head begins."""
    n = 120
    z = np.linspace(0, 1.6, n)
    head = np.sin(np.clip(z - 0.6, 0, 1) * np.pi) ** 0.5
    radius = np.where(z < 0.6, 0.1, 0.1 + 0.15 * head)
    # (64 around: with 24 the head's faces are thin slivers, and geodesics over them
    # are too long for the perimeter dA/dt to show the head's width.)
    tree, _ = tree_of_tube(radius, straight_axis(1.6, n), depth=2, around=64)
    assert len(tree.parent) == 3 and tree.joints[1].kind == "widening"
    assert abs(tree.joints[1].centre[2] - 0.6) < 0.1


def test_bend_close_to_the_border_is_a_bend():
    # A short upper arm: the elbow 1.7-2.3 radii past the part's border. The border is a
    # clean cross-section, so the centre line's corners are searched from it (before, from
    # a radius in: the corner had no room and the bulge on the outside of the bend against
    # the first rings made a false narrowing a radius before the elbow).
    n = 120
    for first in (0.19, 0.25):
        tree, _ = tree_of_tube(np.full(n, 0.1), bent_axis(first, 1.0, 45, n), depth=2)
        assert [j.kind for j in tree.joints] == ["part", "bend"]
        assert abs(tree.joints[1].centre[2] - first) < 0.03
        assert np.hypot(*tree.joints[1].centre[:2]) < 0.03


def _centre_line(turn_at, n=100, width=0.2):
    """A smoothed centre line of bins `width` radii long whose direction turns by
    turn_at(s) degrees at arc length s (radii)."""
    s = (np.arange(n) + 0.5) * width
    angle = np.radians(turn_at(s))
    line = np.cumsum(np.stack([np.sin(angle), np.zeros(n), np.cos(angle)], 1), 0) * width
    return np.stack([limb_profile._smooth(line[:, j], 2.0) for j in range(3)], 1)


def test_a_rounded_elbow_is_a_bend_and_a_curl_is_not():
    # An elbow of 30 degrees rounded over 1.5 radii: the chords from its corner, 2.5 radii
    # each, read 24 degrees (under BEND_DEGREES, as the articulated creatures' elbows), the
    # straight pieces a radius clear of it 30. A tentacle curling by 10 degrees a radius
    # turns as much over the chords, but its pieces are no straight bones: no bend.
    r, width, i, a = np.ones(100), 0.2, 50, 12
    elbow = _centre_line(lambda s: 30 * np.clip((s - 9.25) / 1.5, 0, 1))
    assert limb_profile._turn(elbow, i, a) < limb_profile.BEND_DEGREES
    assert limb_profile._straight_turn(elbow, r, width, i, a) == pytest.approx(30, abs=1.5)
    curl = _centre_line(lambda s: 10 * s)
    assert limb_profile._turn(curl, i, a) == pytest.approx(24, abs=1)
    assert limb_profile._straight_turn(curl, r, width, i, a) == 0.0


def test_a_kink_holds_the_limbs_turning_and_a_curl_spreads_it():
    # The same elbow with its forearm turning 10 degrees more 2.75 radii further on (a
    # forearm is no ruler: creatures 26 and 29's read 5-9 degrees between their
    # halves): the pieces are not straight to STRAIGHT_DEGREES, but the turn within a
    # radius of the corner is most of the centre line's (measured 0.29-0.65 on the
    # articulated creatures' rounded elbows), so the pieces' angle counts. A tentacle
    # curling by 10 degrees a radius turns as much within a radius of any corner, and
    # ten times that along it (PSB Octopus 121-122: 0.07-0.21).
    r, width, i, a = np.ones(100), 0.2, 50, 12
    n, t = len(r), (np.arange(100) + 0.5) * width
    p = np.full(n, 2 * np.pi)
    elbow = _centre_line(lambda s: 30 * np.clip((s - 9.25) / 1.5, 0, 1)
                         + 10 * np.clip((s - 12) / 0.5, 0, 1))
    share = limb_profile._kink_share(elbow, p, r, width, t, n * width)(i)
    assert share >= limb_profile.KINK_SHARE
    assert limb_profile._straight_turn(elbow, r, width, i, a) == 0.0
    assert limb_profile._straight_turn(elbow, r, width, i, a, share) == pytest.approx(32, abs=3)
    curl = _centre_line(lambda s: 10 * s)
    share = limb_profile._kink_share(curl, p, r, width, t, n * width)(i)
    assert share < 0.15
    assert limb_profile._straight_turn(curl, r, width, i, a, share) == 0.0


def test_a_kinks_forearm_turns_where_it_leaves_the_elbow():
    # The rounded elbow of 30 degrees with its forearm curving back by 15 degrees 1.5-2.5
    # radii beyond it (creature 19: a tapering, curving forearm, its halves 13 apart):
    # the chords read 20 degrees and the pieces' axes 23, but the corner holds most of
    # the turning (a kink) and the pieces' halves next to it turn by 25.
    r, width, i, a = np.ones(100), 0.2, 50, 12
    n, t = len(r), (np.arange(100) + 0.5) * width
    elbow = _centre_line(lambda s: 30 * np.clip((s - 9.25) / 1.5, 0, 1)
                         - 15 * np.clip((s - 11.5) / 1.0, 0, 1))
    share = limb_profile._kink_share(elbow, np.full(n, 2 * np.pi), r, width, t, n * width)(i)
    assert share >= limb_profile.KINK_SHARE
    assert limb_profile._turn(elbow, i, a) < limb_profile.BEND_DEGREES
    ((_, u), (_, v)), _ = limb_profile._pieces(elbow, r, width, i, a)
    assert np.degrees(np.arccos(u @ v)) < limb_profile.BEND_DEGREES
    assert limb_profile._straight_turn(elbow, r, width, i, a, share) >= limb_profile.BEND_DEGREES
    assert limb_profile._straight_turn(elbow, r, width, i, a) == 0.0


def test_a_short_limbs_elbow_is_a_corner_when_its_border_is_clean():
    # A limb 4.4 radii long bent by 30 degrees (rounded over a radius) 1.4 radii from its
    # border (creature 28's): its centre line strays 0.23 radius from the chord, under
    # CORNER_TOLERANCE, but over SHORT_CORNER_SHARE of its length: a corner when the
    # border ring is a clean cross-section. Where the border's rings are 15% wider (a cut
    # aslant below an elbow, whose end cap's tilted rings made false corners on creatures
    # 1, 10 and 25) the quarter radius stays.
    n, width = 22, 0.2
    r, t = np.ones(n), (np.arange(n) + 0.5) * width
    elbow = _centre_line(lambda s: 30 * np.clip((s - 0.9) / 1.0, 0, 1), n, width)
    clean = np.full(n, 2 * np.pi)
    fillet = clean.copy()
    fillet[:5] *= 1.15
    reach = np.full(n, 12)
    assert limb_profile._corners(elbow, clean, r, width, t, n * width, reach) == {7: 7}
    assert limb_profile._corners(elbow, fillet, r, width, t, n * width, reach) == {}
    assert limb_profile._corner_tolerance(0, r, n * width) == pytest.approx(0.22)
    assert limb_profile._corner_tolerance(5, r, n * width) == limb_profile.CORNER_TOLERANCE
    assert limb_profile._corner_tolerance(0, r, 10.0) == limb_profile.CORNER_TOLERANCE


def test_a_thin_limb_is_jointed_only_when_stubby():
    # Between SHORT_LIMB_SCALE and MIN_JOINT_SCALE of the mesh's size a limb is split along
    # its length only when it is at most SHORT_LIMB_RADII of its radii long: the
    # articulated creatures' small limbs (0.079-0.080, 6-11 radii) are, the PSB ants' legs
    # (0.075-0.079, 16-21 radii) and the octopus' tentacles (21-30) are not.
    from types import SimpleNamespace

    def limb(radius, radii_long, bins=50):
        return SimpleNamespace(radius=np.full(bins, radius), width=radii_long * radius / bins)

    assert limb_profile._jointed(limb(0.08, 30), 1.0)
    assert limb_profile._jointed(limb(0.079, 10.6), 1.0)
    assert not limb_profile._jointed(limb(0.078, 16), 1.0)
    assert not limb_profile._jointed(limb(0.07, 6), 1.0)


# Creatures 2 and 10: a small limb each (0.079 of the mesh's size, 6.3 and 8.6 radii long)
# bent 2.8 and 4.5 radii out, cut since SHORT_LIMB_SCALE (9 of 11 leaves then; the stub
# limb that level 1 leaves in the body is the rest, a body sub-part since stub_limbs: 2
# 11 leaves, 10 10; 10's stub cut since _bent_stub, 11): 10's joint error 0.055 against 0.095.
@pytest.mark.parametrize("index, leaves, max_joint", [(2, 11, 0.03), (10, 11, 0.06)])
def test_small_stubby_limbs_are_cut_at_their_elbow(index, leaves, max_joint):
    from bench.articulated import articulated_creature, joint_errors

    c = articulated_creature(index)
    r = decompose(c.vertices, c.faces, depth=3)
    assert len(np.unique(r.leaves)) == leaves
    assert np.median(joint_errors(c, r)) <= max_joint


# Creature 2's stub limb (two segments of 131 and 209 faces, 1.6% of the mesh) is body at
# level 1: the maximum of c1 on it persists 0.092 of c1's range, under the 0.10 kept. Its
# protrusion maximum persists 0.094 and sticks out of its region's rim by 3.3 of the rim's
# radius (stub_limbs): at depth >= 2 it is a node below the body (kind sub-part, grown
# down to where its rings from the tip widen into the body), cut at its elbow (a bend
# along its rings). Creature 10's (146 and 231 faces; 336 of its 377 and 26 of the
# body's) has no joint along its rings; its pieces' axes (by their normals) turn by 36
# degrees: cut there since _bent_stub (231 of the tip segment's 231 faces and 31 of the
# first's beyond the cut). Level 1 (r.labels) is as at depth 1.
@pytest.mark.parametrize("index, found, extra, max_ri", [(2, 0.95, 0.15, 0.017),
                                                        (10, 0.85, 0.1, 0.042)])
def test_a_stub_limb_left_in_the_body_is_a_body_sub_part(index, found, extra, max_ri):
    from bench.articulated import articulated_creature
    from bench.metrics import rand_index_error

    c = articulated_creature(index)
    one, r = decompose(c.vertices, c.faces, depth=1), decompose(c.vertices, c.faces, depth=3)
    assert np.array_equal(r.labels, one.labels)
    stubs = [n for n in range(1, len(r.parent)) if r.parent[n] == 0 and r.level[n] == 2]
    assert len(stubs) == 1 and r.joints[stubs[0] - 1].kind == "sub-part"
    stub = tree_surface.subtree_mask(r.leaves, r.parent, stubs[0])
    true_stub = c.labels == {2: 3, 10: 3}[index]
    assert (stub & true_stub).sum() >= found * true_stub.sum()
    assert (stub & ~true_stub).sum() <= extra * true_stub.sum()
    children = [n for n in range(len(r.parent)) if r.parent[n] == stubs[0]]
    assert len(children) == 1 and r.joints[children[0] - 1].kind == "bend"
    assert len(np.unique(r.leaves)) == 11
    assert rand_index_error(r.leaves, c.leaf_labels) <= max_ri


def test_a_tube_axis_from_its_normals():
    # A piece of tube: its axis is the direction its faces' normals least point along
    # (spread 0 on a cylinder); a ball's normals point everywhere (spread near 1).
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], 1)
    axis, spread = limb_profile._tube_axis(np.tile(ring, (5, 1)), np.ones(120))
    assert abs(axis[2]) == pytest.approx(1.0) and spread == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(0)
    ball = rng.normal(size=(4000, 3))
    ball /= np.linalg.norm(ball, axis=1)[:, None]
    assert limb_profile._tube_axis(ball, np.ones(4000))[1] > 0.9


def test_face_normals_from_edge_midpoints():
    # The midpoints of a face's three edges make a triangle parallel to it (none where a
    # face has not three neighbours: an open end).
    from pcaseg_addon.core.dual_graph import build_dual_graph
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    v, f = tube(np.full(30, 0.2), straight_axis(3.0, 30))
    mesh, _ = prepare_mesh(v, f)
    area, centroid, _ = face_geometry(mesh)
    assert np.allclose(centroid, v[f].mean(1))
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    ends = mesh.vertices[graph.vertex_a], mesh.vertices[graph.vertex_b]
    mid, length = 0.5 * (ends[0] + ends[1]), np.linalg.norm(ends[0] - ends[1], axis=1)
    surface = tree_surface._Surface(graph.face_a, graph.face_b, mid, length, centroid, area)
    idx = np.arange(len(f))[::2]
    n = limb_profile._face_normals(surface, idx)
    true = np.cross(v[f[idx, 1]] - v[f[idx, 0]], v[f[idx, 2]] - v[f[idx, 0]])
    true /= np.linalg.norm(true, axis=1)[:, None]
    whole = np.linalg.norm(n, axis=1) > 0  # not on the open end (its 24 faces: even ones)
    assert (~whole).sum() == 24
    assert np.allclose(np.abs((n[whole] * true[whole]).sum(1)), 1.0)


def test_chain_of_joints_follows_depth():
    n = 140
    axis = bent_axis(1.0, 1.4, 60, n)
    # a second bend 0.8 further along the second piece
    s = np.linalg.norm(axis - axis[0], axis=1)
    tree2, _ = tree_of_tube(np.full(n, 0.1), axis, depth=2)
    tree3, _ = tree_of_tube(np.full(n, 0.1), axis, depth=3)
    assert tree2.level.max() == 2 and len(tree3.parent) >= len(tree2.parent)


def test_node_names():
    assert part_tree.node_names(np.array([-1, 0, 0, 1, 3, 1, 2])) == [
        "Body", "Part 1", "Part 2", "Part 1.1", "Part 1.1.1", "Part 1.2", "Part 2.1"]


# Measured (python -m bench.articulated): creatures 4, 16, 23, 25 and 27 get every leaf,
# and 13 (leaf RI 0.014, level 1 0.028, joint error 0.036; before the corners from a clean
# border and no narrowing against the border's fillet, a two-segment leg cut twice),
# leaf RI 0.018, 0.010, 0.022, 0.023 and 0.012 (level 1 against the same leaves 0.038,
# 0.019, 0.038, 0.059 and 0.046), median joint-centre error 0.037, 0.031, 0.035, 0.056 and
# 0.025 of the limb's length (25: three limbs of three segments 3-4 radii long each; 27:
# five limbs, four with hands of 3-4 fingers). Creature 1 (its knee rounded: the chords
# read 22 degrees, the straight pieces 27-32) since STRAIGHT_DEGREES: leaf RI 0.028
# (0.032 before, level 1 0.075), joint error 0.031 (0.049). Creatures 26 (an elbow 3
# radii out, the chords 22 degrees, the forearm's halves 5 apart) and 29 (1.8 radii out,
# 23 degrees, 9 apart) since KINK_SHARE (the corner holds 0.29 and 0.47 of the centre
# line's turning): leaf RI 0.019 and 0.009 (level 1 0.039 and 0.016), joint error 0.038
# and 0.022. Creature 7 (its fourth limb's border ring 14% wider than the limb, the next
# clean ring 0.4 radii in, the elbow 2 radii out) since the corners start at the first
# clean ring: leaf RI 0.015 (level 1 0.036), joint error 0.032. Creature 22 (a small limb
# 0.080 of the mesh's size, 10.6 radii long, bent 5.4 radii out) since SHORT_LIMB_SCALE:
# leaf RI 0.017 (level 1 0.043), joint error 0.028. Creature 19 (an elbow 2.7 radii out
# whose forearm tapers and curves back: chords 18 degrees, pieces 22, their halves next
# to the corner 26, the corner holding 0.48 of the turning) since the kink's turn is
# taken where the forearm leaves it: leaf RI 0.029 (level 1 0.046), joint error 0.025.
# Creature 28 (a limb 4.4 radii long with a clean border, its elbow 1.7 radii out, the
# centre line 0.24 radius off its chord) since SHORT_CORNER_SHARE: leaf RI 0.014 (level 1
# 0.026), joint error 0.035.
@pytest.mark.parametrize("index, max_ri, max_joint", [(4, 0.025, 0.05), (16, 0.015, 0.045),
                                                      (23, 0.03, 0.05), (25, 0.03, 0.07),
                                                      (27, 0.015, 0.03), (13, 0.02, 0.045),
                                                      (1, 0.03, 0.04), (26, 0.025, 0.045),
                                                      (29, 0.015, 0.03), (7, 0.02, 0.04),
                                                      (22, 0.02, 0.035), (19, 0.03, 0.03),
                                                      (28, 0.015, 0.04)])
def test_articulated_creatures(index, max_ri, max_joint):
    from bench.articulated import articulated_creature, joint_errors
    from bench.metrics import rand_index_error

    c = articulated_creature(index)
    r = decompose(c.vertices, c.faces, depth=3)
    assert len(np.unique(r.leaves)) == len(np.unique(c.leaf_labels))
    assert rand_index_error(r.leaves, c.leaf_labels) <= max_ri
    assert rand_index_error(r.leaves, c.leaf_labels) < rand_index_error(r.labels, c.leaf_labels)
    assert np.median(joint_errors(c, r)) <= max_joint


# Hands at bench.articulated's depth 4. 12 and 24: level 1 finds their fingers (24: 3 and
# 3; 12: 3 and 2, a middle finger left in the palm) but before ARM_MIN_RADII 2 and
# FINGER_SPACING 10 one hand of each was not grouped (its arm read 2.5 and 3.0 radii long;
# 12's two fingers 8.1 radii apart), its arm left in the body. Measured at depth 4: every
# leaf (16, 15), leaf RI 0.017 and 0.011 (0.229 and 0.104 before; level 1 0.043, 0.033),
# median joint-centre error 0.029 and 0.034. 6: two arms of three segments with hands,
# whose palms need level 4 (segments at 1-3): 29 of 31 leaves at depth 4 against 25 at
# depth 3, leaf RI 0.019 (0.022). Merged with part B (session 7's corners): 6 30 leaves
# (joint error 0.021), 12 15 (its head no longer cut from its neck; the hands whole).
# 18: three fingers level 1 made one part beside the arm they sit on; the arm's profile
# started from both borders (the body's and that part's) and found no joint: the whole arm
# with its palm one node. A level-1 part's border is where it meets the body only: 29 of
# 34 leaves against 24, leaf RI 0.074 (0.084), median joint-centre error 0.023 (0.070).
# (18 has 7 level-1 parts for 5: one hand's fingers 1 and 5 are parts, four spacings apart,
# not grouped; the others are left in the body beyond a waist: since group_hands' arms
# beyond waists, below.) 6 every leaf (31) since SHORT_LIMB_SCALE: a last segment with its
# palm, 0.078 of the mesh's size and 6.7 radii long, is cut where the palm widens (joint
# error 0.017). 12 every leaf again (16) since SHORT_NECK_RADII: its head's part keeps
# 1.28 radii of the neck, under MIN_SEGMENT_RADII; cut where the head widens.
# 3 every leaf (39) and 24 one too many (16 of 15) since `_palm` looks at the rings up to
# one smoothing radius before a short node's border: 3's and 24's forearm-and-palm nodes
# (no ring left before the border less two radii) are cut at their wrists. 24's 15 was
# right by chance before: two leaves held two true leaves each (that palm with its
# forearm, another arm's upper arm with its forearm) and two fingers were cut at a knuckle.
# 24 every leaf (15, leaf RI 0.0093, joint error 0.027) since a hand's arm bends at its
# elbow however short its bones, a grouped finger keeps its knuckles and a short node's
# palm is sought up to its border (session 10, test below).
@pytest.mark.parametrize("index, leaves, parts, max_ri, max_joint", [
    (12, 16, 3, 0.02, 0.035), (24, 15, 3, 0.012, 0.03), (6, 31, 5, 0.021, 0.02),
    (3, 39, 5, 0.03, 0.015)])
def test_hands_at_depth_4(index, leaves, parts, max_ri, max_joint):
    from bench.articulated import articulated_creature, joint_errors
    from bench.metrics import rand_index_error

    c = articulated_creature(index)
    r = decompose(c.vertices, c.faces, depth=4)
    assert len(np.unique(r.leaves)) == leaves
    assert r.n_parts == parts
    assert rand_index_error(r.leaves, c.leaf_labels) <= max_ri
    assert np.median(joint_errors(c, r)) <= max_joint


def test_a_hands_short_arm_bends_at_its_elbow_and_its_fingers_stay_whole():
    # Creature 24's first arm (a grouped hand's: upper arm 1.2 radii from the shoulder,
    # 0.9 of them in its part, forearm 0.7, palm, three fingers): its centre line up to
    # the first ring its fingers leave has a corner 1.0 radius out turning 26 degrees,
    # 0.145 radius off the chord (tolerance 5% of those 2.7 radii, 0.136); before, the
    # one corner sought to a radius from the tip was the palm's (2.3 radii out) and the
    # cut went through the palm, upper arm and forearm one leaf. The forearm-and-palm
    # node is then cut at its wrist from the rings up to its border. Its second hand's
    # fingers (whole capsules) were cut 22-25% along (a bend at level 4).
    from bench.articulated import articulated_creature, joint_errors

    c = articulated_creature(24)
    r = decompose(c.vertices, c.faces, depth=4)
    errors = joint_errors(c, r)
    assert errors[1] <= 0.04  # the elbow (0.30 of the limb's length off before)
    leaves = c.leaf_labels
    found = [np.bincount(r.leaves[leaves == t]).argmax() for t in (3, 4, 5)]
    assert len(set(found)) == 3  # upper arm, forearm, palm
    for finger in (12, 14):  # 159 and 166 of their faces a leaf of their own before
        share = np.bincount(r.leaves[leaves == finger]).max() / (leaves == finger).sum()
        assert share >= 0.95


def test_an_arm_beyond_a_waist_carries_its_fingers():
    # Creature 18 (see above): one hand's outer fingers are level-1 parts, not grouped
    # (four spacings apart), and the body's waist cuts off the arm's forearm, palm and
    # middle fingers. A piece beyond a waist carrying two or more level-1 parts at its far
    # end, touching nothing else, is an arm (group_hands, _arms_beyond_waists): the piece and the parts
    # one level-1 part, the parts its fingers, the palm and the three middle fingers found
    # in it. Measured at depth 4: 6 level-1 parts (7 before; true 5), 35 leaves of 34 (29
    # before), leaf RI 0.068 (0.073), level-1 RI 0.128 (0.182), joints found 28 of 28
    # (21), median joint-centre error 0.010 (0.026). Since MIN_SUBPART_MESH_SHARE every
    # leaf in count (34): the 35th was a sliver of 12 faces (0.00024 of the mesh) between
    # a palm and a finger level 1 found, a sub-part of a node of 400 faces.
    from bench.articulated import articulated_creature, joint_errors
    from bench.metrics import rand_index_error

    c = articulated_creature(18)
    r = decompose(c.vertices, c.faces, depth=4)
    assert r.n_parts == 6 and len(np.unique(r.leaves)) == len(np.unique(c.leaf_labels)) == 34
    assert rand_index_error(r.leaves, c.leaf_labels) <= 0.07
    assert rand_index_error(r.labels, c.leaf_labels) <= 0.13
    errors = joint_errors(c, r)
    assert np.all(np.asarray(errors) < 1.0) and np.median(errors) <= 0.015
    assert not any(j.kind == "waist" for j in r.joints)


def test_fingers_of_a_hand_hang_below_their_arm():
    # Creature 21: three limbs with hands of 4, 4 and 3 fingers. Level 1 (depth 1) makes
    # each finger it finds (9: both middle fingers stay in their palms) a part and leaves
    # the arms in the body; at depth >= 2 each hand's fingers and the arm they sit on are
    # one level-1 part, the fingers nodes below the arm's deepest segment the depth
    # allows, the two missed fingers found in their palms and the third hand's palm cut
    # from its forearm: every leaf found (21). Measured: 3 parts (9 at depth 1), 11
    # fingers, leaf RI 0.036 (level 1 0.123), median joint-centre error 0.011 of the
    # limb's length.
    from bench.articulated import articulated_creature, joint_errors
    from bench.metrics import rand_index_error

    c = articulated_creature(21)
    one = decompose(c.vertices, c.faces, depth=1)
    r = decompose(c.vertices, c.faces, depth=3)
    assert one.n_parts == 9 and r.n_parts == c.n_parts == 3
    fingers = [j.node for j in r.joints if j.kind == "finger"]
    assert len(fingers) == 11
    assert len(np.unique(r.leaves)) == len(np.unique(c.leaf_labels)) == 21
    assert [j.kind for j in r.joints].count("palm") == 1
    assert all(r.level[f] == 3 and r.level[r.parent[f]] == 2 for f in fingers)
    for f in fingers:  # each finger lies in its arm's level-1 part
        top = r.parent[f]
        while r.parent[top] != 0:
            top = r.parent[top]
        assert np.all(r.labels[r.leaves == f] == top)
    assert np.all(r.parent[1:] < np.arange(1, len(r.parent)))
    assert rand_index_error(r.leaves, c.leaf_labels) <= 0.04
    assert rand_index_error(r.labels, c.leaf_labels) <= 0.13
    assert np.median(joint_errors(c, r)) <= 0.02


def test_an_upper_arm_that_thickens_to_its_shoulder_stays_in_its_arm():
    # Creature 3: five arms of two segments with hands. One upper arm is a cone, its rings
    # from the fingers' roots widening at 0.13-0.2 of radius per length from the elbow to
    # the shoulder: cut where they are 20% over the arm's thinnest (ARM_WIDENING_START),
    # 71% of it was body. The shoulder's rise is where they also grow faster than
    # ARM_RISE_SLOPE: measured at depth 2, that upper arm 0.92 in its arm's part (0.29
    # before), the other four 0.995-1.0 as before; creature 15's two such 0.79 and 0.73
    # (0.23, 0.28); leaf counts, PSB and the other creatures unchanged.
    from bench.articulated import articulated_creature

    c = articulated_creature(3)
    r = decompose(c.vertices, c.faces, depth=2)
    for palm in [leaf for leaf, name in enumerate(c.leaf_names) if name == "palm"]:
        part = c.leaf_part[palm]
        upper = [leaf for leaf in range(len(c.leaf_part))
                 if c.leaf_part[leaf] == part and c.leaf_parent[leaf] == 0][0]
        arm = np.bincount(r.labels[c.leaf_labels == palm]).argmax()
        assert arm > 0 and np.mean(r.labels[c.leaf_labels == upper] == arm) >= 0.9
        assert np.mean(c.labels[r.labels == arm] == 0) <= 0.07


def test_palms_are_cut_from_their_forearms():
    # Creature 0: two arms of two segments with hands of three fingers. On the arm whose
    # fingers level 1 found (grouped), the chain leaves forearm and palm one node; the
    # rings from the fingers' roots narrow from the palm into the forearm: the palm is cut
    # off a third of the way down (PALM_CUT), a node of its own at level 3. (The other
    # arm's hand is one level-3 node with its forearm: its chain, seg 1 cut twice, uses
    # the depth up.) Measured: 12 leaves of 15, leaf RI 0.076, the palm 90% of the true
    # one's faces (purity 0.74).
    from bench.articulated import articulated_creature

    c = articulated_creature(0)
    r = decompose(c.vertices, c.faces, depth=3)
    palms = [j.node for j in r.joints if j.kind == "palm"]
    assert len(palms) == 1 and all(r.level[p] == 3 for p in palms)
    for p in palms:
        truth = c.leaf_labels[r.leaves == p]
        palm = int(np.argmax(np.bincount(truth)))
        assert c.leaf_names[palm] == "palm"
        assert np.mean(r.leaves[c.leaf_labels == palm] == p) >= 0.85


def test_body_is_split_only_at_a_waist():
    """At depth >= 2 a body that is a chain of tubes (an ant's head and thorax) is split
    where it narrows; a straight tube or a short round body is not. The body stays node 0,
    its pieces are children of it at level 2 (level 1 is the labels', unchanged), numbered
    after the level-1 parts, named Body.N."""
    # (48 around, 40 rings: faces about square, see the neck's test.)
    n = 40
    z = np.linspace(0, 2, n)
    waist = 0.2 - 0.1 * np.exp(-(((z - 1.0) / 0.15) ** 2))
    for radius, length, pieces in ((waist, 2.0, 2), (np.full(n, 0.2), 2.0, 1),
                                   (np.full(n, 0.4), 0.8, 1)):
        tree, _ = tree_of_tube(radius, straight_axis(length, n), depth=2, base_rows=n,
                               around=48)
        assert len(tree.parent) == pieces
        assert tree.parent.tolist() == [-1] + [0] * (pieces - 1)
        assert tree.level.tolist() == [0] + [2] * (pieces - 1)
        assert (tree.labels == 0).all()
        if pieces == 2:
            assert part_tree.node_names(tree.parent, tree.level) == ["Body", "Body.1"]
            assert tree.joints[0].kind == "waist"
            assert abs(tree.joints[0].centre[2] - 1.0) < 0.15
        one, _ = tree_of_tube(radius, straight_axis(length, n), depth=1, base_rows=n,
                              around=48)
        assert len(one.parent) == 1


def test_a_body_with_one_part_is_split_at_its_waist_from_the_part():
    """A body that meets one level-1 part (PSB Bearing 341/342: a shaft beyond its pin) is
    profiled from that part's border, like a limb, and split where it narrows however
    short it is for its girth (L^2 / A about 0.9 here, under BODY_TUBE_RATIO: profiled from
    one end of its longest path, as a body of several parts is, it stays whole)."""
    n = 40
    z = np.linspace(0, 2, n)
    radius = np.where(z < 0.3, 0.1, 0.3 - 0.1 * np.exp(-(((z - 1.2) / 0.12) ** 2)))
    tree, centroid = tree_of_tube(radius, straight_axis(2.0, n), depth=2, base_rows=6,
                                  around=48, stem=True)
    assert tree.parent.tolist() == [-1, 0, 0] and tree.level.tolist() == [0, 1, 2]
    assert tree.joints[1].kind == "waist" and abs(tree.joints[1].centre[2] - 1.2) < 0.15
    assert (tree.labels[tree.leaves == 2] == 0).all()
    one, _ = tree_of_tube(radius, straight_axis(2.0, n), depth=1, base_rows=6, around=48,
                          stem=True)
    assert len(one.parent) == 2


def test_node_names_of_the_body_pieces():
    """The level-1 parts are 'Part N', the body's pieces (level 2 below it) 'Body.N'."""
    parent = np.array([-1, 0, 0, 1, 0, 4])
    level = np.array([0, 1, 1, 2, 2, 3])
    assert part_tree.node_names(parent, level) == [
        "Body", "Part 1", "Part 2", "Part 1.1", "Body.1", "Body.1.1"]


@pytest.mark.shared_data
def test_a_hands_five_fingers_are_digits(shared_data):
    # PSB 182 and 183 (hands: palm and wrist the body, no arm): the five fingers pass the
    # hands' tests but have no arm below them, so they are digits. 182's thumb is not cut
    # at its last knuckle (a bend: the tree's leaves were its level 1 and that one cut,
    # RI 0.2369 against 0.2329 now). 183's thumb, cut short by level 1 (1,081 faces, 0.43
    # of the fingers' median; its human segment 35% in it), grows back to where its rings
    # widen into the palm, its border cleaned as level 1's (RI 0.1083 -> 0.0657). At depth 1
    # both are the paper's parts.
    from bench.evaluate import load_model
    from bench.metrics import SegmentationEvaluator, rand_index_error

    v, f, truths = load_model(shared_data / "psb", 182)
    r = decompose(v, f, depth=2)
    assert len(np.unique(r.leaves)) == r.n_parts + 1 == 7
    assert np.mean([rand_index_error(r.leaves, t) for t in truths]) <= 0.234
    v, f, truths = load_model(shared_data / "psb", 183)
    one, r = decompose(v, f, depth=1), decompose(v, f, depth=2)
    assert one.n_parts == r.n_parts == 5
    thumb = 1 + int(np.argmin(np.bincount(one.labels)[1:]))
    assert np.sum(r.labels == r.labels[one.labels == thumb][0]) > 2 * np.sum(one.labels == thumb)
    assert np.mean([rand_index_error(r.leaves, t) for t in truths]) <= 0.07
    assert np.mean([rand_index_error(one.labels, t) for t in truths]) >= 0.105
    # Its new border cleaned (the rings' cut across the centre line measured 1.27).
    assert SegmentationEvaluator(v, f).border_jaggedness(r.labels).max() <= 1.07


@pytest.mark.shared_data
def test_a_grown_digits_border_is_cleaned_with_outward_normals(shared_data):
    # The grown-back thumb of PSB 183 is cleaned with the edge costs level 1 used (outward
    # normals): the same hand wound inside out gives the same tree (4,896 faces differed
    # when the tree cleaned it with the input's normals as they were).
    from bench.evaluate import load_model

    v, f, _ = load_model(shared_data / "psb", 183)
    f = np.asarray(f)
    a, b = decompose(v, f, depth=2, cores=1), decompose(v, f[:, ::-1], depth=2, cores=1)
    assert np.array_equal(a.labels, b.labels)
    assert np.array_equal(a.leaves, b.leaves)
