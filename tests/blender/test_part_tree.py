"""The part tree in Blender: the leaf attribute, the tree in the results list, Select Part
and Split Parts on a node and its subtree, leaf vertex groups, depth in the batch report."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import bpy, face_values, link_bmesh


def tree_object(name="Arms"):
    """A creature with three limbs of two segments bent at their joints (about 5.8k
    triangles), as a Blender object."""
    from bench.creatures import make_creature

    import bmesh

    c = make_creature(n_limbs=3, seed=1, resolution=24, max_bend_degrees=70.0, segments=2)
    # Built with bmesh: bpy 5.0.1 crashes in edges.foreach_set("select") on a mesh fresh
    # from from_pydata (which Select Part and Split Parts use).
    bm = bmesh.new()
    verts = [bm.verts.new(v) for v in c.vertices.tolist()]
    for f in c.faces.tolist():
        bm.faces.new([verts[i] for i in f])
    return link_bmesh(bm, name)


@pytest.fixture
def tree(addon):
    obj = tree_object()
    obj.pcaseg.depth = 2
    obj.pcaseg.write_part_groups = True
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    return obj


def _selected(mesh):
    selected = np.empty(len(mesh.polygons), bool)
    mesh.polygons.foreach_get("select", selected)
    return selected


def _subtree(obj, node):
    parts = obj.pcaseg.parts
    inside = {node}
    for p in parts:
        if p.parent in inside:
            inside.add(p.label)
    return np.isin(face_values(obj.data, "pcaseg_leaf"), sorted(inside))


def test_default_depth_is_the_cores(addon):
    from pcaseg_addon.core import pipeline

    assert tree_object().pcaseg.depth == pipeline.DEFAULT_DEPTH == 2


def test_tree_is_written_beside_the_parts(tree):
    from pcaseg_addon.core import decompose

    mesh = tree.data
    parts = tree.pcaseg.parts
    labels, leaves = face_values(mesh, "pcaseg_part"), face_values(mesh, "pcaseg_leaf")
    n_parts = int(labels.max())
    assert len(parts) > n_parts + 1  # some part was split
    assert [p.label for p in parts] == list(range(len(parts)))
    assert parts[0].name == "Body" and parts[0].parent == -1 and parts[0].level == 0
    for p in parts[1:]:
        assert p.level == parts[p.parent].level + 1
        if p.level == 1:
            assert p.name == f"Part {p.label}" and p.parent == 0
        else:
            assert p.name.startswith(parts[p.parent].name + ".")
            top = p
            while top.level > 1:
                top = parts[top.parent]
            assert np.all(labels[leaves == p.label] == top.label)  # inside its level-1 part
        assert p.joint_radius > 0 and abs(np.linalg.norm(p.joint_normal) - 1) < 1e-5
        assert p.n_faces == int(_subtree(tree, p.label).sum())
    assert parts[0].n_faces == int((leaves == 0).sum())  # the body: its own faces
    # The same as the core's result on the same mesh.
    v = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", v)
    f = np.empty(len(mesh.polygons) * 3, np.int64)
    mesh.polygons.foreach_get("vertices", f)
    r = decompose(v.reshape(-1, 3), f.reshape(-1, 3), depth=2)
    np.testing.assert_array_equal(leaves, r.leaves)
    np.testing.assert_array_equal(labels, r.labels)
    assert [p.name for p in parts] == r.node_names


def test_leaf_vertex_groups_sum_to_one_and_part_groups_cover_parts(tree):
    parts = tree.pcaseg.parts
    n = len(tree.data.vertices)
    total = np.zeros(n)
    for p in parts:
        group = tree.vertex_groups[p.vertex_group]
        for v in tree.data.vertices:
            for g in v.groups:
                if g.group == group.index:
                    total[v.index] += g.weight
    np.testing.assert_allclose(total, 1.0, atol=1e-5)
    level1 = [p for p in parts if p.level == 1]
    assert all(p.subtree_group == f"{p.name} (all)" for p in level1)
    assert all(not p.subtree_group for p in parts if p.level != 1)


def test_select_part_takes_the_subtree(tree):
    parts = tree.pcaseg.parts
    split = next(p for p in parts if p.level == 1 and any(q.parent == p.label for q in parts))
    for node in (split.label, next(q.label for q in parts if q.parent == split.label)):
        assert bpy.ops.pcaseg.select_part(part=node) == {"FINISHED"}
        bpy.ops.object.mode_set(mode="OBJECT")
        np.testing.assert_array_equal(_selected(tree.data), _subtree(tree, node))
    labels = face_values(tree.data, "pcaseg_part")
    np.testing.assert_array_equal(_subtree(tree, split.label), labels == split.label)


def test_split_parts_of_a_node(tree):
    parts = tree.pcaseg.parts
    split = next(p for p in parts if p.level == 1 and any(q.parent == p.label for q in parts))
    children = [q for q in parts if q.parent == split.label]
    n_faces = len(tree.data.polygons)
    assert bpy.ops.pcaseg.split_parts(node=split.label) == {"FINISHED"}
    assert len(tree.data.polygons) == n_faces
    own = bpy.data.objects[f"Arms {split.name}"]
    assert len(own.data.polygons) == split.n_faces - sum(c.n_faces for c in children)
    for child in children:
        piece = bpy.data.objects[f"Arms {child.name}"]
        assert len(piece.data.polygons) == child.n_faces


def test_rename_a_node_renames_its_groups(tree):
    parts = tree.pcaseg.parts
    arm = next(p for p in parts if p.level == 1)
    arm.name = "Arm"
    assert "Arm" in tree.vertex_groups and "Arm (all)" in tree.vertex_groups
    assert "Arm faces" in tree.data.attributes


def test_results_list_folds_sub_parts(tree):
    from pcaseg_addon.panels.main import PCASEG_UL_parts

    class Stub:  # what filter_items reads of the list
        filter_name = ""
        bitflag_filter_item = 1 << 30

    parts = tree.pcaseg.parts
    flags, new_index = PCASEG_UL_parts.filter_items(Stub(), bpy.context, tree.pcaseg, "parts")
    assert all(flags)
    # Depth first: every node right under its parent or under an earlier sibling's subtree.
    shown = sorted(range(len(parts)), key=new_index.__getitem__)
    assert shown[0] == 0 and sorted(new_index) == list(range(len(parts)))
    for above, below in zip(shown, shown[1:]):
        p = parts[below]
        assert p.parent == above or p.parent <= 0 or _ancestor(parts, parts[above], p.parent)
    assert any(p.level > 1 for p in parts)
    split = next(p for p in parts if p.level == 1 and any(q.parent == p.label for q in parts))
    split.expanded = False
    flags, _ = PCASEG_UL_parts.filter_items(Stub(), bpy.context, tree.pcaseg, "parts")
    hidden = {p.label for p in parts if not flags[p.label]}
    assert hidden == {p.label for p in parts if _ancestor(parts, p, split.label)}


def _ancestor(parts, p, node):
    while p.parent > 0:
        if p.parent == node:
            return True
        p = parts[p.parent]
    return False


def test_batch_depth_flag_and_report_tree(addon, tmp_path):
    from pcaseg_addon import report_schema
    from pcaseg_addon.blender import batch

    obj = tree_object("Arms")
    path = tmp_path / "arms.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    out = tmp_path / "arms.json"
    assert batch.main(["--blend", str(path), "--depth", "2", "--json", str(out)]) == 0
    report = json.load(open(out))
    assert report_schema.validate(report) == [] and report_schema.consistency(report) == []
    assert report["overrides"] == {"depth": 2}
    [obj] = report["objects"]
    assert obj["parameters"]["depth"] == 2
    tree = obj["tree"]
    assert len(tree) > obj["n_parts"] + 1 and tree[0]["joint"] is None
    assert {n["joint"]["kind"] for n in tree[1:]} >= {"part"}
    assert any(n["level"] == 2 for n in tree)


@pytest.mark.shared_data
def test_a_body_with_pieces(addon, shared_data):
    """PSB Ant 82: the body is split at its waist (head from thorax); the piece hangs below
    the body at level 2 as 'Body.1', its faces body in pcaseg_part (level 1 as at depth 1),
    in the list right under the body, with a vertex group and a bone of its own."""
    import bmesh

    from pcaseg_addon import psb_io
    from pcaseg_addon.core import decompose
    from pcaseg_addon.panels.main import PCASEG_UL_parts

    path = shared_data / "psb" / "off" / "82.off"
    if not path.exists():
        pytest.skip(f"{path} is missing")
    v, f = psb_io.read_off(str(path))
    bm = bmesh.new()
    verts = [bm.verts.new(x) for x in v.tolist()]
    for face in f.tolist():
        bm.faces.new([verts[i] for i in face])
    obj = link_bmesh(bm, "Ant")
    obj.pcaseg.depth = 2
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    parts = obj.pcaseg.parts
    labels, leaves = face_values(obj.data, "pcaseg_part"), face_values(obj.data, "pcaseg_leaf")
    np.testing.assert_array_equal(labels, decompose(v, f, depth=1).labels)
    pieces = [p for p in parts if p.parent == 0 and p.level == 2]
    assert [p.name for p in pieces] == ["Body.1"]
    piece = pieces[0]
    assert piece.label > max(p.label for p in parts if p.level == 1)
    assert (labels[leaves == piece.label] == 0).all() and piece.n_faces == (leaves == piece.label).sum()
    assert piece.joint_radius > 0
    flags, position = PCASEG_UL_parts.filter_items(
        SimpleNamespace(bitflag_filter_item=1, filter_name=""), bpy.context, obj.pcaseg, "parts")
    assert all(flags) and position[piece.label] == 1  # right under the body
    assert piece.vertex_group in obj.vertex_groups
    assert bpy.ops.pcaseg.select_part(part=piece.label) == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    # (Blender also selects the odd face whose corners all lie on the piece: PSB meshes have
    # slivers along the cut.)
    selected, own = _selected(obj.data), leaves == piece.label
    assert selected[own].all() and (selected & ~own).sum() <= 0.01 * own.sum()
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}
    bones = obj.pcaseg.armature.data.bones
    assert len(bones) == len(parts) and bones["Body.1"].parent.name == "Body"
