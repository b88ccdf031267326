"""Create Armature (issue 13) in real Blender: a bone per node of the part tree at its
joint, .L/.R on mirrored parts, smooth weights that sum to 1 and stay in the joint's
parts, a 60-degree pose that moves nothing else, and PCASeg's armature only replaced,
cleared and undone, never the user's."""

import math

import numpy as np
import pytest

from conftest import limbs_object

bpy = pytest.importorskip("bpy", reason="needs Blender's bpy module")

from bench import rig_pose  # noqa: E402
from bench.creatures import hard_creature  # noqa: E402


def rigged_creature(index):
    c = hard_creature(index)
    obj, arm, rig = rig_pose.rig_mesh(f"Creature {index}", c.vertices, c.faces,
                                      rig_pose.creature_tree(c))
    return c, obj, arm, rig


def check_rig(obj, arm, rig, joints, parent):
    bones = arm.data.bones
    assert len(bones) == len(parent)  # the non-body nodes plus the root
    world = arm.matrix_world
    to_mesh = obj.matrix_world.inverted()
    for node in range(1, len(parent)):
        bone = bones[rig.names[node]]
        assert bone.parent.name == rig.names[parent[node]]
        head = np.array(to_mesh @ (world @ bone.head_local))
        length = bone.length
        assert np.linalg.norm(head - joints[node - 1]) <= 0.05 * length, bone.name
    w = rig_pose.weights(obj, rig.names)
    assert np.abs(w.sum(axis=1) - 1).max() < 1e-5
    worst, share = rig_pose.bleed(w, rig.parent, np.maximum(rig.vertex_node, 0))
    assert worst == 0.0
    modifier = obj.modifiers[obj.pcaseg.rig_modifier]
    assert modifier.type == "ARMATURE" and modifier.object == arm
    return w


@pytest.mark.parametrize("index", [1, 3, 5])
def test_creature_rig_bones_weights_and_pose(addon, index):
    c, obj, arm, rig = rigged_creature(index)
    check_rig(obj, arm, rig, c.joints[1:], c.leaf_parent)
    names = [b.name for b in arm.data.bones]
    if c.symmetric:
        for a, b in c.mirror_pairs:
            for node in np.flatnonzero(c.leaf_part == a):
                name = rig.names[node]
                assert name[-2:] in (".L", ".R")
                other = name[:-2] + (".R" if name.endswith(".L") else ".L")
                assert other in names
                # Mirror images in the armature's space (X is the mirror normal), rolls too.
                left, right = arm.data.bones[name].matrix_local, arm.data.bones[other].matrix_local
                flip = np.diag([-1.0, 1.0, 1.0])
                assert np.allclose(flip @ np.array(left.translation), np.array(right.translation),
                                   atol=0.05 * arm.data.bones[name].length)
                for axis in (1, 2):  # Y (the bone) and Z (its roll) are reflected
                    a_ = flip @ np.array(left.col[axis][:3])
                    assert a_ @ np.array(right.col[axis][:3]) > 0.95
    else:
        assert not any(n.endswith((".L", ".R")) for n in names)
    m = rig_pose.pose_measure(obj, arm, rig_pose.pick_bone(arm), 60.0)
    assert m["outside_move"] <= 1e-6
    assert m["zone_stretch"] < 3.0


@pytest.mark.shared_data
@pytest.mark.parametrize("model", ["1", "2"])
def test_psb_human_rig(addon, shared_data, model):
    path = shared_data / "psb" / "off" / f"{model}.off"
    if not path.exists():
        pytest.skip(f"{path} is missing")
    v, f, tree = rig_pose.psb_tree(str(path))
    obj, arm, rig = rig_pose.rig_mesh(f"Human {model}", v, f, tree)
    joints = np.array([j.centre for j in tree[2]])
    check_rig(obj, arm, rig, joints, tree[1])
    m = rig_pose.pose_measure(obj, arm, rig_pose.pick_bone(arm), 60.0)
    assert m["outside_move"] <= 1e-6
    assert m["zone_stretch"] < 3.0


def test_operator_rerun_clear_and_the_users_own_rig(addon):
    obj = limbs_object()
    # The user's own armature and modifier, which PCASeg must leave alone.
    own = bpy.data.objects.new("My Rig", bpy.data.armatures.new("My Rig"))
    bpy.context.scene.collection.objects.link(own)
    mine = obj.modifiers.new("My Armature", "ARMATURE")
    mine.object = own
    group = obj.vertex_groups.new(name="my group")
    group.add([0, 1], 0.5, "REPLACE")
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}
    arm = obj.pcaseg.armature
    assert arm is not None and len(arm.data.bones) == len(obj.pcaseg.parts)
    assert obj.parent == arm
    for bone in arm.data.bones:
        assert bone.name in obj.vertex_groups
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}  # again: replaced, not added
    rigs = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    assert sorted(o.name for o in rigs) == sorted(["My Rig", obj.pcaseg.armature.name])
    assert [m.name for m in obj.modifiers].count(obj.pcaseg.rig_modifier) == 1
    assert len([m for m in obj.modifiers if m.type == "ARMATURE"]) == 2
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert [o.name for o in bpy.data.objects if o.type == "ARMATURE"] == ["My Rig"]
    assert [m.name for m in obj.modifiers] == ["My Armature"] and mine.object == own
    assert [g.name for g in obj.vertex_groups] == ["my group"]
    assert obj.parent is None and obj.pcaseg.armature is None


def test_undo_create_armature(addon):
    obj = limbs_object()
    name = obj.name
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    bpy.ops.ed.undo_push(message="Decompose")
    assert bpy.ops.pcaseg.create_armature() == {"FINISHED"}
    bpy.ops.ed.undo_push(message="Create Armature")
    assert bpy.data.objects[name].pcaseg.armature is not None
    bpy.ops.ed.undo()
    obj = bpy.data.objects[name]
    assert obj.pcaseg.armature is None and not obj.modifiers
    assert not [o for o in bpy.data.objects if o.type == "ARMATURE"]
    bpy.ops.ed.redo()
    assert bpy.data.objects[name].pcaseg.armature is not None


def test_decompose_writes_smooth_weights_and_the_armature_as_outputs(addon):
    obj = limbs_object()
    obj.pcaseg.write_smooth_weights = True
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    names = [n for n in obj.pcaseg.rig_groups.split("\n") if n]
    assert len(names) == len(obj.pcaseg.parts)
    w = rig_pose.weights(obj, names)
    assert np.abs(w.sum(axis=1) - 1).max() < 1e-5
    assert ((w > 0) & (w < 1)).any(axis=1).sum() > ((w > 0).sum(axis=1) > 1).sum() * 0.5
    obj.pcaseg.write_armature = True
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert obj.pcaseg.armature is not None
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert not obj.vertex_groups and not obj.modifiers


def test_blend_width_default_is_the_cores(addon):
    from pcaseg_addon.core.rig import DEFAULT_BLEND

    assert math.isclose(bpy.types.Object.bl_rna.properties["pcaseg"].fixed_type
                        .properties["blend_width"].default, DEFAULT_BLEND, rel_tol=1e-6)


def test_batch_armature_flag(addon, tmp_path):
    from pcaseg_addon.blender import batch

    obj = limbs_object("Limbs")
    blend = tmp_path / "limbs.blend"
    out = tmp_path / "rigged.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert batch.main(["--blend", str(blend), "--armature", "--blend-width", "0.5",
                       "--output", str(out)]) == 0
    bpy.ops.wm.open_mainfile(filepath=str(out))
    obj = bpy.data.objects["Limbs"]
    arm = obj.pcaseg.armature
    assert arm is not None and arm.type == "ARMATURE"
    assert len(arm.data.bones) == len(obj.pcaseg.parts)
    assert obj.modifiers[obj.pcaseg.rig_modifier].object == arm
    assert batch.main(["--blend-width", "0"]) == 2
