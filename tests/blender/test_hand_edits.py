"""Fixing a result by hand (issue 17) in real Blender: Merge Parts, Assign to Part, Split
Part Here, Move Cut and Re-decompose Part each leave every output in agreement (each
face's part attribute, leaf attribute, Boolean attributes, face set, dominant vertex group
and material name the same part), undo restores the state before exactly, and Clear still
gives the mesh back bit for bit."""

import numpy as np
import pytest

from conftest import bpy, creature_object, decorate, face_values, limbs_object, snapshot

from bench.rig_pose import weights as vertex_weights  # noqa: E402


# --- the outputs agree --------------------------------------------------------------------

def part_groups(obj):
    """Each node's vertex group name (the face-area one, or the skin weights' by node)."""
    state = obj.pcaseg
    if state.rig_groups:
        return state.rig_groups.split("\n")
    return [p.vertex_group for p in state.parts]


def check_consistent(obj):
    """Every output PCASeg wrote names the same part for every face."""
    from pcaseg_addon.core.editing import level_one  # (scipy: imported when the tests run)

    mesh, state = obj.data, obj.pcaseg
    parts = list(state.parts)
    assert [p.label for p in parts] == list(range(len(parts)))
    parent = np.array([p.parent for p in parts])
    assert parent[0] == -1 and all(0 <= parent[n] < n for n in range(1, len(parent)))
    leaves = face_values(mesh, "pcaseg_leaf")
    labels = face_values(mesh, "pcaseg_part")
    assert leaves.min() >= 0 and leaves.max() < len(parts)
    assert np.array_equal(labels, level_one(parent)[leaves])
    # Parents before children, every node with faces in its subtree, levels right.
    for p in parts[1:]:
        assert p.level == parts[p.parent].level + 1
    below = np.zeros((len(parts), len(leaves)), bool)
    for n in reversed(range(len(parts))):
        below[n] |= leaves == n
        if n:
            below[parent[n]] |= below[n]
    for p in parts:
        faces = (leaves == 0) if p.label == 0 else below[p.label]
        assert faces.any(), p.name
        assert p.n_faces == faces.sum(), p.name
        if p.attribute:  # the Boolean attribute of the part (with its sub-parts)
            assert np.array_equal(face_values(mesh, p.attribute, bool), faces), p.name
    if state.wrote_face_sets:
        assert np.array_equal(face_values(mesh, ".sculpt_face_set"), leaves + 1)
    if ".pcaseg_prev_material_index" in mesh.attributes:
        index = np.empty(len(mesh.polygons), np.int32)
        mesh.polygons.foreach_get("material_index", index)
        slot_part = {i: m.name for i, m in enumerate(mesh.materials) if m is not None}
        wanted = np.array(["PCASeg " + p.name for p in parts])
        got = np.array([slot_part.get(i, "") for i in range(len(mesh.materials))])
        assert np.array_equal(got[index], wanted[leaves])
    groups = part_groups(obj)
    if any(groups):
        w = vertex_weights(obj, groups)
        corner_vertex = np.empty(len(mesh.loops), np.int32)
        mesh.loops.foreach_get("vertex_index", corner_vertex)
        from pcaseg_addon.blender.mesh_data import loop_faces

        corner_face = loop_faces(mesh)
        score = np.zeros((len(leaves), len(groups)))
        np.add.at(score, corner_face, w[corner_vertex])
        dominant = np.argmax(score, axis=1)
        if state.rig_groups:
            # Skin weights blend across each joint over a ring radius on both sides: there
            # the part's parent or child may weigh more, never another part.
            near = (dominant == leaves) | (dominant == parent[leaves]) | (parent[dominant] == leaves)
            assert near.all()
            assert np.mean(dominant == leaves) > 0.75
        else:
            # Face-area weights: exactly on every face off the borders, nearly all on them.
            low = np.full(len(mesh.vertices), len(parts))
            high = np.full(len(mesh.vertices), -1)
            np.minimum.at(low, corner_vertex, leaves[corner_face])
            np.maximum.at(high, corner_vertex, leaves[corner_face])
            inner = np.ones(len(leaves), bool)  # no corner on a border
            np.logical_and.at(inner, corner_face, (low == high)[corner_vertex])
            assert np.array_equal(dominant[inner], leaves[inner])
            assert np.mean(dominant == leaves) > 0.95
    if state.armature is not None:
        assert sorted(b.name for b in state.armature.data.bones) == sorted(groups)
    # The list is the tree the attributes hold, and the report says what was done.
    assert state.hand_edits == 0 or "By hand: " in state.report


def node_of(obj, name):
    return next(p.label for p in obj.pcaseg.parts if p.name == name)


# --- the operations ---------------------------------------------------------------------

def select_faces(obj, faces):
    from pcaseg_addon.operators.select_part import set_face_selection

    set_face_selection(obj.data, faces)


def limb_loop(obj, x=2.0):
    """Select the ring of edges around the +X limb of limbs_object at x (Edit Mode after)."""
    mesh = obj.data
    co = np.array([v.co[:] for v in mesh.vertices])
    ring = np.isclose(co[:, 0], x) & (np.abs(co[:, 1]) < 1.01) & (np.abs(co[:, 2]) < 1.01)
    pairs = np.array([e.vertices[:] for e in mesh.edges])
    mesh.vertices.foreach_set("select", ring)
    mesh.edges.foreach_set("select", ring[pairs].all(axis=1))
    mesh.polygons.foreach_set("select", np.zeros(len(mesh.polygons), bool))
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.context.tool_settings.mesh_select_mode = (False, True, False)


def limb_node(obj, axis=0, sign=1):
    """The level-1 node of limbs_object's limb along axis."""
    leaves = face_values(obj.data, "pcaseg_leaf")
    labels = face_values(obj.data, "pcaseg_part")
    centres = np.array([p.center[:] for p in obj.data.polygons])
    far = sign * centres[:, axis] > 3.0
    return int(np.bincount(labels[far]).argmax()), leaves


def op_merge_into_parent(obj):
    obj.pcaseg.active_part = 1
    assert bpy.ops.pcaseg.merge_parts() == {"FINISHED"}


def op_merge_two(obj):
    assert bpy.ops.pcaseg.merge_parts(parts="1, 2") == {"FINISHED"}


def op_assign(obj):
    node, leaves = limb_node(obj, 0, 1)
    other, _ = limb_node(obj, 1, 1)
    labels = face_values(obj.data, "pcaseg_part")
    select_faces(obj, labels == other)
    bpy.ops.object.mode_set(mode="EDIT")
    obj.pcaseg.active_part = node
    assert bpy.ops.pcaseg.assign_to_part() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")


def op_assign_new(obj):
    centres = np.array([p.center[:] for p in obj.data.polygons])
    select_faces(obj, (centres[:, 2] > 0.9) & (np.abs(centres[:, 0]) < 0.6) & (centres[:, 2] < 1.1))
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.pcaseg.assign_to_part(new_part=True) == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")


def op_split_cursor(obj):
    node, _ = limb_node(obj, 0, 1)
    obj.pcaseg.active_part = node
    bpy.context.scene.cursor.location = (2.6, 0.0, 0.0)
    assert bpy.ops.pcaseg.split_part(at="CURSOR") == {"FINISHED"}


def op_split_edges(obj):
    node, _ = limb_node(obj, 0, 1)
    obj.pcaseg.active_part = node
    limb_loop(obj, 2.5)
    assert bpy.ops.pcaseg.split_part() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")


def op_move_out(obj):
    node, _ = limb_node(obj, 0, 1)
    assert bpy.ops.pcaseg.move_cut(part=node, offset=1.2) == {"FINISHED"}


def op_move_in(obj):
    node, _ = limb_node(obj, 0, 1)
    assert bpy.ops.pcaseg.move_cut(part=node, offset=-1.0) == {"FINISHED"}


def op_redecompose(obj):
    assert bpy.ops.pcaseg.redecompose_part(part=0, depth=1) == {"FINISHED"}


def op_slider(obj):
    """The Cut slider dragged (three live steps), then settled (the timer's call)."""
    from pcaseg_addon.blender import edits

    node, _ = limb_node(obj, 0, 1)
    obj.pcaseg.active_part = node
    for value in (0.3, 0.7, 1.1):
        obj.pcaseg.cut_offset = value
    assert edits.finish_cut(obj)


OPERATIONS = [op_merge_into_parent, op_merge_two, op_assign, op_assign_new, op_split_cursor,
              op_split_edges, op_move_out, op_move_in, op_slider, op_redecompose]
IDS = [f.__name__[3:] for f in OPERATIONS]


def decomposed(**outputs):
    obj = limbs_object()
    obj.pcaseg.depth = 1
    for name, value in outputs.items():
        setattr(obj.pcaseg, "write_" + name, value)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert len(obj.pcaseg.parts) == 5  # the body and four limbs
    check_consistent(obj)
    return obj


@pytest.mark.parametrize("operation", OPERATIONS, ids=IDS)
def test_outputs_agree_after_each_edit(addon, operation):
    obj = decomposed()
    before = [(p.name, p.n_faces) for p in obj.pcaseg.parts]
    operation(obj)
    check_consistent(obj)
    if operation is not op_redecompose:  # (the limbs' body has no salient part of its own)
        assert [(p.name, p.n_faces) for p in obj.pcaseg.parts] != before
    assert obj.pcaseg.hand_edits == 1 and obj.pcaseg.report.count("By hand: ") == 1


def creature_split(obj):
    """Split Part 1 of a creature at the 3D cursor, put halfway along it."""
    centres = np.array([p.center[:] for p in obj.data.polygons])
    labels = face_values(obj.data, "pcaseg_part")
    part = centres[labels == 1]
    far = np.linalg.norm(part - centres[labels == 0].mean(0), axis=1)
    bpy.context.scene.cursor.location = part[np.argsort(far)[len(far) // 2]]
    assert bpy.ops.pcaseg.split_part(part=1, at="CURSOR") == {"FINISHED"}


@pytest.mark.parametrize("operation", [
    lambda obj: bpy.ops.pcaseg.merge_parts(parts="1 2"), creature_split,
    lambda obj: bpy.ops.pcaseg.move_cut(part=2, offset=-0.5),
    lambda obj: bpy.ops.pcaseg.move_cut(part=2, offset=0.5)],
    ids=["merge_two", "split_cursor", "move_in", "move_out"])
def test_outputs_agree_with_the_armature_and_part_groups(addon, operation):
    obj = creature_object()
    obj.pcaseg.depth = 1
    obj.pcaseg.write_part_groups = True
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}
    operation(obj)
    check_consistent(obj)
    arm = obj.pcaseg.armature
    assert arm is not None and len(arm.data.bones) == len(obj.pcaseg.parts)
    assert obj.modifiers[obj.pcaseg.rig_modifier].object == arm


def test_a_chain_of_edits_keeps_the_names_and_the_report(addon):
    obj = decomposed()
    obj.pcaseg.parts[2].name = "Tail"
    for operation in (op_move_in, op_split_cursor, op_merge_into_parent, op_redecompose):
        operation(obj)
        check_consistent(obj)
    assert "Tail" in [p.name for p in obj.pcaseg.parts]
    assert "Tail" in obj.vertex_groups and "PCASeg Tail" in bpy.data.materials
    assert obj.pcaseg.report.count("By hand: ") == 4 == obj.pcaseg.hand_edits


@pytest.mark.parametrize("operation", OPERATIONS, ids=IDS)
def test_undo_restores_the_state_before(addon, operation):
    obj = decomposed()
    name = obj.name
    bpy.ops.ed.undo_push(message="Decompose")
    before = snapshot(obj), [(p.name, p.label, p.parent, p.n_faces) for p in obj.pcaseg.parts]
    operation(obj)
    bpy.ops.ed.undo_push(message=operation.__name__)  # background mode pushes none itself
    bpy.ops.ed.undo()
    obj = bpy.data.objects[name]
    after = snapshot(obj), [(p.name, p.label, p.parent, p.n_faces) for p in obj.pcaseg.parts]
    assert after == before
    assert obj.pcaseg.hand_edits == 0


def decomposed_with_user_data():
    """The limbs with the user's own data on them, decomposed; and their snapshot before."""
    obj = limbs_object()
    obj.pcaseg.depth = 1
    decorate(obj)
    bpy.ops.object.mode_set(mode="EDIT")  # (a round trip drops unused UV selection layers)
    bpy.ops.object.mode_set(mode="OBJECT")
    before = snapshot(obj)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    return obj, before


@pytest.mark.parametrize("operation", OPERATIONS, ids=IDS)
def test_clear_after_edits_restores_the_mesh_bit_for_bit(addon, operation):
    obj, before = decomposed_with_user_data()
    operation(obj)
    check_consistent(obj)
    bpy.ops.object.mode_set(mode="OBJECT")
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert snapshot(obj) == before


def test_edits_from_edit_mode_keep_edit_mode(addon):
    obj = decomposed()
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.pcaseg.merge_parts(parts="3 4") == {"FINISHED"}
    assert obj.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    check_consistent(obj)


def test_merge_in_edit_mode_takes_the_parts_of_the_selected_faces(addon):
    obj = decomposed()
    labels = face_values(obj.data, "pcaseg_part")
    one = np.zeros(len(labels), bool)
    for part in (2, 3):
        one[np.flatnonzero(labels == part)[:3]] = True
    select_faces(obj, one)
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.pcaseg.merge_parts() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    check_consistent(obj)
    assert len(obj.pcaseg.parts) == 4
    assert np.array_equal(face_values(obj.data, "pcaseg_part") == 2, np.isin(labels, (2, 3)))


def test_move_cut_moves_the_faces_nearest_the_border(addon):
    obj = decomposed()
    node, leaves = limb_node(obj, 0, 1)
    x = np.array([p.center[0] for p in obj.data.polygons])
    limb = leaves == node
    assert bpy.ops.pcaseg.move_cut(part=node, offset=1.2) == {"FINISHED"}
    node, shorter = limb_node(obj, 0, 1)
    lost = limb & (shorter != node)
    assert lost.any() and not (shorter == node)[~limb].any()
    assert x[lost].max() <= x[shorter == node].min() + 1e-6  # the ring nearest the body
    assert bpy.ops.pcaseg.move_cut(part=node, offset=-1.2) == {"FINISHED"}
    node, longer = limb_node(obj, 0, 1)
    won = (longer == node) & (shorter != node)
    assert won.any() and x[won].max() <= x[shorter == node].min() + 1e-6
    check_consistent(obj)


def test_split_along_edges_cuts_exactly_there(addon):
    obj = decomposed()
    op_split_edges(obj)
    centres = np.array([p.center[:] for p in obj.data.polygons])
    child = obj.pcaseg.parts[obj.pcaseg.active_part]
    assert child.level == 2
    leaves = face_values(obj.data, "pcaseg_leaf")
    assert np.array_equal(leaves == child.label, (centres[:, 0] > 2.5) & (np.abs(centres[:, 1]) < 1)
                          & (np.abs(centres[:, 2]) < 1))


def test_bad_requests_say_why(addon):
    obj = decomposed()
    # An operator's error message is a RuntimeError when a script calls it.
    for parts, message in (("0", "no parent"), ("9", "nodes 0 to 4"), ("two", "node numbers")):
        with pytest.raises(RuntimeError, match=message):
            bpy.ops.pcaseg.merge_parts(parts=parts)
    bpy.context.scene.cursor.location = (0, 0, 0)
    with pytest.raises(RuntimeError, match="edge loop"):
        bpy.ops.pcaseg.split_part(part=0, at="CURSOR")
    with pytest.raises(RuntimeError, match="no border"):
        bpy.ops.pcaseg.move_cut(part=0, offset=1.0)
    # Assigning needs Edit Mode (poll says so) and a selection.
    with pytest.raises(RuntimeError, match="Edit Mode"):
        bpy.ops.pcaseg.assign_to_part()
    select_faces(obj, np.zeros(len(obj.data.polygons), bool))
    bpy.ops.object.mode_set(mode="EDIT")
    with pytest.raises(RuntimeError, match="Select the faces"):
        bpy.ops.pcaseg.assign_to_part()
    bpy.ops.object.mode_set(mode="OBJECT")
    assert obj.pcaseg.hand_edits == 0
    check_consistent(obj)


def test_outputs_that_edits_do_not_touch_stay(addon):
    obj = decomposed()
    protrusion = face_values(obj.data, "pcaseg_protrusion", np.float32)
    image = obj.pcaseg.pca_image.name
    op_merge_two(obj)
    assert np.array_equal(face_values(obj.data, "pcaseg_protrusion", np.float32), protrusion)
    assert obj.pcaseg.pca_image.name == image and image in bpy.data.images
    # The tools that read the result read the edited one.
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}
    assert len(obj.pcaseg.armature.data.bones) == len(obj.pcaseg.parts) == 4
    obj.pcaseg.display = "PARTS"
    check_consistent(obj)


def test_decompose_again_resets_the_hand_edits(addon):
    obj = decomposed()
    op_merge_two(obj)
    assert obj.pcaseg.hand_edits == 1
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}  # scripts: no question
    assert obj.pcaseg.hand_edits == 0 and len(obj.pcaseg.parts) == 5
    assert "By hand" not in obj.pcaseg.report


def test_renaming_a_part_renames_its_bone_and_group(addon):
    obj = decomposed()
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}
    arm = obj.pcaseg.armature
    node = 3
    old = obj.pcaseg.rig_groups.split("\n")[node]
    obj.pcaseg.parts[node].name = "Tail"
    new = obj.pcaseg.rig_groups.split("\n")[node]
    assert new.startswith("Tail") and old not in arm.data.bones
    assert new in arm.data.bones and new in obj.vertex_groups and old not in obj.vertex_groups
    if old.endswith((".L", ".R")):
        assert new == "Tail" + old[-2:]
    check_consistent(obj)


def test_creature_edits_agree(addon):
    obj = creature_object()
    obj.pcaseg.depth = 1
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    obj.pcaseg.active_part = 1
    assert bpy.ops.pcaseg.redecompose_part(depth=2) == {"FINISHED"}
    check_consistent(obj)
    n = len(obj.pcaseg.parts)
    assert obj.pcaseg.parts[4].level == 1
    assert bpy.ops.pcaseg.merge_parts(parts="4") == {"FINISHED"}  # a leg into the body
    check_consistent(obj)
    assert len(obj.pcaseg.parts) == n - 1
    # Re-decompose the body: the leg is found again, a new part.
    assert bpy.ops.pcaseg.redecompose_part(part=0, depth=1) == {"FINISHED"}
    check_consistent(obj)
    assert len(obj.pcaseg.parts) == n and obj.pcaseg.hand_edits == 3


def test_assign_smooths_the_border_only_where_it_changed(addon):
    """The selection's saw-toothed outline is redrawn by the automatic clean-up near the
    edit (as core editing.assign does on the same arrays); faces farther away keep their
    part bit for bit."""
    from bench.metrics import SegmentationEvaluator
    from pcaseg_addon.blender import edits
    from pcaseg_addon.core import editing

    obj = creature_object(resolution=32)
    obj.pcaseg.depth = 1
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    tree, surface = edits.read_tree(obj), edits.surface(obj)
    part = 1
    inside = tree.leaves == part
    border = surface.touching(inside, tree.leaves == 0)
    centre = surface.centroid[np.flatnonzero(border)[0]]
    ball = np.linalg.norm(surface.centroid - centre, axis=1) < 0.5 * np.sqrt(
        surface.area[inside].sum() / np.pi)
    select_faces(obj, ball & (tree.leaves == 0))
    bpy.ops.object.mode_set(mode="EDIT")  # (Edit Mode may add faces whose corners all are)
    bpy.ops.object.mode_set(mode="OBJECT")
    faces = edits.selected_faces(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    obj.pcaseg.active_part = part
    assert bpy.ops.pcaseg.assign_to_part() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    check_consistent(obj)
    leaves = face_values(obj.data, "pcaseg_leaf")
    assert np.array_equal(leaves, editing.assign(tree, faces, part, surface=surface).leaves)
    raw = editing.assign(tree, faces, part).leaves
    far = ~editing.near_faces(surface, faces,
                              editing.SMOOTH_REACH * np.median(surface.graph.weight))
    assert np.array_equal(leaves[far], raw[far]) and not np.array_equal(leaves, raw)
    evaluator = SegmentationEvaluator(surface.mesh.vertices,
                                      np.array([p.vertices[:] for p in obj.data.polygons]))
    jagged = [evaluator.border_jaggedness((x == part).astype(np.int64))[0] for x in (raw, leaves)]
    assert jagged[1] < jagged[0], jagged


# --- Move Cut's slider --------------------------------------------------------------------

def slide(obj, node, *values):
    """Drag the results list's Cut slider of node through values (each a live step), as
    the panel does: the active row, then the property."""
    obj.pcaseg.active_part = node
    for value in values:
        obj.pcaseg.cut_offset = value
        assert obj.pcaseg.parts[node].cut_offset == pytest.approx(value)


def test_the_cut_slider_recuts_live_and_every_output_follows(addon):
    from pcaseg_addon.blender import edits
    from pcaseg_addon.core import editing

    obj = decomposed()
    node, leaves = limb_node(obj, 0, 1)
    tree = edits.read_tree(obj)
    expected = editing.move_cut(tree, editing.rings(edits.surface(obj), tree, node), 1.2)
    slide(obj, node, 0.3, 0.6, 0.9, 1.2)
    # Live: the cheap outputs follow at once, the rest when the slide settles.
    _, live = limb_node(obj, 0, 1)
    assert (live != leaves).any() and obj.pcaseg.cut_pending and obj.pcaseg.hand_edits == 0
    assert edits.finish_cut(obj)  # (the timer's call, SETTLE_SECONDS after the last step)
    check_consistent(obj)
    assert obj.pcaseg.hand_edits == 1 and not obj.pcaseg.cut_pending
    assert obj.pcaseg.cut_offset == pytest.approx(1.2)
    # The core's cut of the border by 1.2 radii from where Decompose put it.
    assert np.array_equal(face_values(obj.data, "pcaseg_leaf"), expected.leaves)
    # Move Cut takes the same steps: back by 1.2, the border is where Decompose put it.
    assert bpy.ops.pcaseg.move_cut(part=node, offset=-1.2) == {"FINISHED"}
    check_consistent(obj)
    assert obj.pcaseg.cut_offset == pytest.approx(0.0)
    assert np.array_equal(face_values(obj.data, "pcaseg_leaf"), leaves)
    assert obj.pcaseg.hand_edits == 1  # (the same border slid on: one hand edit)


def test_the_cut_slider_stops_before_the_part_vanishes(addon):
    obj = decomposed()
    node, _ = limb_node(obj, 0, 1)
    slide(obj, node, 2.0)
    obj.pcaseg.cut_offset = 50.0  # beyond the tip: refused, the slider stays
    assert obj.pcaseg.cut_offset == pytest.approx(2.0)
    obj.pcaseg.active_part = 0
    obj.pcaseg.cut_offset = 1.0  # the body has no border: nothing happens
    assert obj.pcaseg.cut_offset == 0.0


def test_undo_of_a_slide_restores_and_redo_finishes_it(addon):
    obj = decomposed()
    name = obj.name
    node, _ = limb_node(obj, 0, 1)
    bpy.ops.ed.undo_push(message="Decompose")
    before = snapshot(obj), [(p.name, p.n_faces, p.cut_offset) for p in obj.pcaseg.parts]
    slide(obj, node, 0.4, 0.8, -0.6)
    bpy.ops.ed.undo_push(message="Cut")  # what releasing the slider pushes: the live state
    bpy.ops.ed.undo()
    obj = bpy.data.objects[name]
    assert (snapshot(obj), [(p.name, p.n_faces, p.cut_offset) for p in obj.pcaseg.parts]) == before
    bpy.ops.ed.redo()  # the live state comes back, and is finished at once
    obj = bpy.data.objects[name]
    assert not obj.pcaseg.cut_pending and obj.pcaseg.hand_edits == 1
    check_consistent(obj)
    assert obj.pcaseg.parts[node].cut_offset == pytest.approx(-0.6)


def test_the_cut_slider_after_other_edits_decompose_and_clear(addon):
    from pcaseg_addon.blender import edits

    obj = decomposed()
    node, _ = limb_node(obj, 0, 1)
    slide(obj, node, 0.5)
    others = [p.label for p in obj.pcaseg.parts if p.label not in (0, node)]
    # Another edit finishes the live cut first; the untouched border keeps its offset.
    assert bpy.ops.pcaseg.merge_parts(parts=f"{others[0]} {others[1]}") == {"FINISHED"}
    check_consistent(obj)
    assert obj.pcaseg.hand_edits == 2 and "moved the cut" in obj.pcaseg.report
    node, _ = limb_node(obj, 0, 1)
    assert obj.pcaseg.parts[node].cut_offset == pytest.approx(0.5)
    assert all(p.cut_offset == 0 for p in obj.pcaseg.parts if p.label != node)
    # Sliding on goes on from there.
    slide(obj, node, 0.8)
    assert edits.finish_cut(obj)
    check_consistent(obj)
    assert bpy.ops.pcaseg.redecompose_part(part=0, depth=1) == {"FINISHED"}
    node, _ = limb_node(obj, 0, 1)
    assert obj.pcaseg.parts[node].cut_offset == pytest.approx(0.8)  # its faces did not move
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert all(p.cut_offset == 0 for p in obj.pcaseg.parts)
    slide(obj, node, 0.3)
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert obj.pcaseg.cut_offset == 0.0 and not obj.pcaseg.cut_pending
    assert not edits.finish_cut(obj)


def test_edits_keep_the_colours_of_the_parts_they_leave(addon):
    obj = decomposed()
    obj.pcaseg.display = "PARTS"
    colours = {p.name: tuple(p.colour) for p in obj.pcaseg.parts}
    op_merge_two(obj)  # Part 2 goes: Parts 3 and 4 are nodes 2 and 3 now
    check_consistent(obj)
    for p in obj.pcaseg.parts:
        assert tuple(p.colour) == colours[p.name], p.name
        assert tuple(bpy.data.materials["PCASeg " + p.name].diffuse_color) == pytest.approx(
            colours[p.name])
    op_split_cursor(obj)
    new = obj.pcaseg.parts[obj.pcaseg.active_part]
    assert new.name not in colours
    assert tuple(new.colour) not in [tuple(p.colour) for p in obj.pcaseg.parts if p != new]
    # The viewport's Parts colours follow the parts' own.
    from pcaseg_addon.blender import display, mesh_data, results

    shown, _ = display.corner_colours(obj, "PARTS")
    leaves = face_values(obj.data, "pcaseg_leaf")[mesh_data.loop_faces(obj.data)]
    for p in obj.pcaseg.parts:
        mine = shown[leaves == p.label]
        assert np.abs(mine - np.array(results.part_colour(p.colour_index))).min(axis=0).max() < 1e-6


def test_clear_during_a_live_slide_restores_the_mesh_bit_for_bit(addon):
    obj, before = decomposed_with_user_data()
    obj.pcaseg.display = "PARTS"
    node, _ = limb_node(obj, 0, 1)
    slide(obj, node, 0.5, -0.5)
    assert obj.pcaseg.cut_pending
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert snapshot(obj) == before


def test_sliding_the_same_border_on_is_one_hand_edit(addon):
    from pcaseg_addon.blender import edits

    obj = decomposed()
    node, _ = limb_node(obj, 0, 1)
    slide(obj, node, 0.4)
    assert edits.finish_cut(obj)  # (a pause longer than SETTLE_SECONDS)
    slide(obj, node, 0.9)
    assert edits.finish_cut(obj)
    name = obj.pcaseg.parts[node].name
    assert obj.pcaseg.hand_edits == 1
    assert obj.pcaseg.report.splitlines()[-1] == f"By hand: moved the cut of {name} by +0.90 radii"
    check_consistent(obj)
