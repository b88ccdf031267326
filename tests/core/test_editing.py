"""core/editing.py on arrays: the hand edits of a part tree (issue 17)."""

import numpy as np
import pytest

from bench.creatures import make_creature
from pcaseg_addon.core import MeshError, boundary, decompose, editing


def tube(n_rows=20, n_around=12, length=4.0):
    """An open cylinder along +X from x=0, quads, rows of faces numbered from x=0."""
    angle = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    x = np.linspace(0, length, n_rows + 1)
    v = np.array([(xi, np.cos(a), np.sin(a)) for xi in x for a in angle])
    faces = []
    for r in range(n_rows):
        for k in range(n_around):
            a, b = r * n_around + k, r * n_around + (k + 1) % n_around
            faces.append([a, b, b + n_around, a + n_around])
    return v, np.array(faces)


def tube_tree(n_rows=20, n_around=12, cut=8):
    """The tube's first `cut` rows are the body, the rest Part 1."""
    v, f = tube(n_rows, n_around)
    row = np.repeat(np.arange(n_rows), n_around)
    leaves = (row >= cut).astype(np.int64)
    return v, f, row, editing.Tree(leaves, np.array([-1, 0]), ["Body", "Arm"])


@pytest.fixture(scope="module")
def creature():
    c = make_creature(4, seed=1, resolution=16)
    r = decompose(c.vertices, c.faces)
    tree = editing.Tree(r.leaves.astype(np.int64), r.parent, r.node_names)
    return c, r, tree, editing.Surface(c.vertices, c.faces)


def check(tree):
    """A tidy tree: parents first, the level-1 parts 1..K, every node with faces."""
    n = len(tree.parent)
    assert tree.parent[0] == -1 and all(0 <= tree.parent[i] < i for i in range(1, n))
    level = tree.level
    assert np.all(np.diff(level) >= 0)
    assert len(tree.names) == n == len(tree.origin)
    for node in range(n):
        assert editing.subtree_faces(tree, node).any()


def test_tidy_keeps_an_unchanged_tree(creature):
    _, r, tree, _ = creature
    again = editing.tidy(tree.leaves, tree.parent, tree.names)
    assert np.array_equal(again.leaves, tree.leaves) and np.array_equal(again.parent, tree.parent)
    assert again.names == tree.names
    assert np.array_equal(again.labels, r.labels)


def test_tidy_drops_empty_nodes_and_renumbers():
    leaves = np.array([0, 0, 2, 2, 3, 3])
    parent = np.array([-1, 0, 0, 2])
    tree = editing.tidy(leaves, parent, ["Body", "Gone", "Arm", "Hand"])
    assert tree.names == ["Body", "Arm", "Hand"]
    assert list(tree.parent) == [-1, 0, 1] and list(tree.origin) == [0, 2, 3]
    assert list(tree.leaves) == [0, 0, 1, 1, 2, 2] and list(tree.labels) == [0, 0, 1, 1, 1, 1]


def test_merge_into_the_parent_and_of_siblings(creature):
    _, _, tree, _ = creature
    merged = editing.merge(tree, [1])
    check(merged)
    assert len(merged.parent) == len(tree.parent) - 1
    assert np.array_equal(merged.leaves == 0, np.isin(tree.leaves, [0, 1]))
    assert "Part 1" not in merged.names
    two = editing.merge(tree, [2, 3])
    check(two)
    node = two.names.index("Part 2")
    assert np.array_equal(two.leaves == node, np.isin(tree.leaves, [2, 3]))
    with pytest.raises(MeshError, match="no parent"):
        editing.merge(tree, [0])


def test_merge_keeps_the_children_of_a_merged_node():
    leaves = np.array([0, 1, 1, 2, 3])
    tree = editing.Tree(leaves, np.array([-1, 0, 0, 2]), ["Body", "A", "B", "B.1"])
    merged = editing.merge(tree, [1, 2])
    check(merged)
    assert merged.names == ["Body", "A", "B.1"] and list(merged.parent) == [-1, 0, 1]


def test_assign_to_a_part_and_to_a_new_one(creature):
    _, _, tree, _ = creature
    faces = tree.leaves == 2
    moved = editing.assign(tree, faces, 1)
    check(moved)
    assert "Part 2" not in moved.names and (moved.leaves[faces] == 1).all()
    some = np.flatnonzero(tree.leaves == 0)[:20]
    new = editing.assign(tree, some, None)
    check(new)
    child = int(np.flatnonzero(new.origin == -1)[0])
    assert new.parent[child] == 0 and new.names[child] == "Part 5"
    assert np.array_equal(np.flatnonzero(new.leaves == child), some)
    with pytest.raises(MeshError, match="Select"):
        editing.assign(tree, np.zeros(len(tree.leaves), bool), 1)


def test_rings_are_rows_of_a_tube():
    v, f, row, tree = tube_tree()
    surface = editing.Surface(v, f)
    ring = editing.rings(surface, tree, 1)
    assert ring.radius == pytest.approx(1.0, rel=0.02)  # the circle through 12 points
    step = 4.0 / 20
    expected = np.where(row >= 8, (row - 8 + 0.5) * step, -(8 - row - 0.5) * step)
    assert np.allclose(ring.position, expected, atol=0.02 * step)


@pytest.mark.parametrize("offset, first", [(0.0, 8), (0.5, 10), (1.0, 13), (-0.5, 6), (-1.0, 3)])
def test_move_cut_moves_whole_rows(offset, first):
    v, f, row, tree = tube_tree()
    surface = editing.Surface(v, f)
    moved = editing.move_cut(tree, editing.rings(surface, tree, 1), offset)
    # radius ~0.99 and rows 0.2 apart: a border at 8 + offset * 0.99 / 0.2 rows.
    assert np.array_equal(moved.leaves == 1, row >= first)
    assert np.array_equal(editing.cut_leaves(tree, editing.rings(surface, tree, 1), offset),
                          moved.leaves)


def test_move_cut_there_and_back_is_where_it_started():
    v, f, row, tree = tube_tree()
    surface = editing.Surface(v, f)
    there = editing.move_cut(tree, editing.rings(surface, tree, 1), 0.7)
    back = editing.move_cut(there, editing.rings(surface, there, 1), -0.7)
    assert np.array_equal(back.leaves, tree.leaves)


def test_split_at_a_point_cuts_a_tube_across(creature):
    v, f, row, tree = tube_tree(n_rows=30, cut=6)
    surface = editing.Surface(v, f)
    split = editing.split_at_point(surface, tree, 1, np.array([3.0, 1.0, 0.0]))
    check(split)
    assert split.names == ["Body", "Arm", "Arm.1"] and list(split.parent) == [-1, 0, 1]
    tip = split.leaves == 2
    # Whole rings of the tube from near x = 3: every ring of a plain tube is as short as
    # the next, so the clean-up may settle anywhere in its band around the cursor's ring.
    cut_rows = np.unique(row[tip])
    assert cut_rows.max() == 29 and np.all(np.diff(cut_rows) == 1)
    # (the band: its half-width in ring radii (1.0 here), plus the half step of its seeds)
    band = boundary.DEFAULT_BAND_WIDTH * boundary.OUTWARD_SHARE * 1.0 + 4.0 / 30
    assert abs(cut_rows.min() - 22.5) * 4.0 / 30 <= band
    for r in cut_rows:
        assert tip[row == r].all()


def test_split_along_edges_and_the_body(creature):
    v, f, row, tree = tube_tree(n_rows=30, cut=6)
    surface = editing.Surface(v, f)
    loop = np.array([[20 * 12 + k, 20 * 12 + (k + 1) % 12] for k in range(12)])
    split = editing.split_along_edges(surface, tree, 1, loop)
    assert np.array_equal(split.leaves == 2, row >= 20)
    body = editing.split_along_edges(surface, tree, 0, np.array([[3 * 12 + k, 3 * 12 + (k + 1) % 12]
                                                                 for k in range(12)]))
    assert np.array_equal(body.leaves == 2, row < 3) and body.parent[2] == 0
    with pytest.raises(MeshError, match="closed loop"):
        editing.split_along_edges(surface, tree, 1, loop[:5])


def test_split_moves_the_children_on_the_tip_side():
    v, f = tube(30, 12)
    row = np.repeat(np.arange(30), 12)
    leaves = np.where(row < 6, 0, np.where(row < 25, 1, 2))
    tree = editing.Tree(leaves, np.array([-1, 0, 1]), ["Body", "Arm", "Hand"])
    surface = editing.Surface(v, f)
    loop = np.array([[15 * 12 + k, 15 * 12 + (k + 1) % 12] for k in range(12)])
    split = editing.split_along_edges(surface, tree, 1, loop)
    check(split)
    assert split.names == ["Body", "Arm", "Arm.1", "Hand"]
    assert list(split.parent) == [-1, 0, 1, 2]  # the hand hangs off the new forearm


def test_redecompose_a_part_keeps_the_rest(creature):
    c, r, tree, _ = creature
    new, result = editing.redecompose(c.vertices, c.faces, None, tree, 0, depth=1)
    check(new)
    for node in range(1, len(tree.parent)):  # the parts stay as they were
        kept = int(np.flatnonzero(new.origin == node)[0])
        assert np.array_equal(new.leaves == kept, tree.leaves == node)
    part, _ = editing.redecompose(c.vertices, c.faces, None, tree, 1, depth=2)
    check(part)
    outside = ~editing.subtree_faces(tree, 1)
    assert np.array_equal(part.leaves[outside], tree.leaves[outside])
    assert np.array_equal(editing.subtree_faces(part, 1), editing.subtree_faces(tree, 1))


def test_redecompose_the_body_finds_a_merged_part_again(creature):
    c, _, tree, _ = creature
    merged = editing.merge(tree, [4])
    again, _ = editing.redecompose(c.vertices, c.faces, None, merged, 0, depth=1)
    check(again)
    new = [n for n in range(1, len(again.parent)) if again.origin[n] == -1]
    assert new and again.names[new[0]] == "Part 4"  # the free name
    lost = tree.leaves == 4
    overlap = max(((again.leaves == n) & lost).sum() / ((again.leaves == n) | lost).sum()
                  for n in new)
    assert overlap > 0.8


@pytest.fixture(scope="module")
def fine_creature():
    c = make_creature(4, seed=1, resolution=32)
    r = decompose(c.vertices, c.faces)
    tree = editing.Tree(r.leaves.astype(np.int64), r.parent, r.node_names)
    return c, tree, editing.Surface(c.vertices, c.faces)


def ball_at_border(surface, tree, part):
    """The parent's faces in a ball on the part's border: a saw-toothed face selection."""
    inside = tree.leaves == part
    border = surface.touching(inside, tree.leaves == tree.parent[part])
    centre = surface.centroid[np.flatnonzero(border)[0]]
    radius = 0.5 * np.sqrt(surface.area[inside].sum() / np.pi)
    near = np.linalg.norm(surface.centroid - centre, axis=1) < radius
    return near & (tree.leaves == tree.parent[part])


@pytest.mark.parametrize("new_part", [False, True], ids=["to_the_part", "to_a_new_part"])
def test_assign_smooths_the_new_border_only_near_it(fine_creature, new_part):
    from bench.metrics import SegmentationEvaluator

    c, tree, surface = fine_creature
    evaluator = SegmentationEvaluator(c.vertices, c.faces)
    reach = editing.SMOOTH_REACH * np.median(surface.graph.weight)
    for part in range(1, len(tree.parent)):
        faces = ball_at_border(surface, tree, part)
        node = None if new_part else part
        raw = editing.assign(tree, faces, node)
        smooth = editing.assign(tree, faces, node, surface=surface)
        check(smooth)
        target = int(np.flatnonzero(smooth.origin == (-1 if new_part else part))[0])
        assert np.array_equal(raw.origin, smooth.origin)
        # Far from the edit every face is as the plain assignment left it, bit for bit.
        far = ~editing.near_faces(surface, faces, reach)
        assert np.array_equal(smooth.leaves[far], raw.leaves[far])
        # The border the selection left is smoother (the automatic ones score 1.03-1.05
        # here, the selection's 1.13-1.22), and nearly all of the selection stays assigned.
        raw_jag, smooth_jag = (evaluator.border_jaggedness(np.where(t.leaves == target, 1, 0))[0]
                               for t in (raw, smooth))
        assert smooth_jag < raw_jag - 0.03 and smooth_jag < 1.13, (part, raw_jag, smooth_jag)
        assert np.mean(smooth.leaves[faces] == target) > 0.85


def test_edits_keep_the_body_pieces_below_the_body():
    """A piece of the body (a waist of the part tree: below the body at level 2) stays one
    through the edits: its faces are body in the labels, it is numbered after the level-1
    parts, and a new part under the body comes before it."""
    leaves = np.array([0, 0, 1, 1, 2, 2, 3])
    tree = editing.Tree(leaves, np.array([-1, 0, 0, 2]), ["Body", "Arm", "Body.1", "Body.1.1"],
                        body_piece=np.array([False, False, True, False]))
    assert list(tree.level) == [0, 1, 2, 3] and tree.n_parts == 1
    assert list(tree.labels) == [0, 0, 1, 1, 0, 0, 0]
    again = editing.tidy(tree.leaves, tree.parent, tree.names, body_piece=tree.pieces())
    assert list(again.level) == [0, 1, 2, 3] and list(again.labels) == list(tree.labels)
    new = editing.assign(tree, np.array([1]), None)
    check(new)
    assert new.names == ["Body", "Arm", "Part 1", "Body.1", "Body.1.1"]
    assert list(new.level) == [0, 1, 1, 2, 3] and list(new.labels) == [0, 2, 1, 1, 0, 0, 0]
    merged = editing.merge(tree, [0, 2])  # the piece back into the body: its child a part
    check(merged)
    assert merged.names == ["Body", "Arm", "Body.1.1"] and list(merged.level) == [0, 1, 1]
    assert merged.body_piece is None and list(merged.labels) == [0, 0, 1, 1, 0, 0, 2]
