"""PCASeg's armature and smooth skin weights on a decomposed mesh, and their removal.

What is PCASeg's: the armature object recorded in ``obj.pcaseg.armature`` (and marked
with ARMATURE_MARK), the Armature modifier named in ``obj.pcaseg.rig_modifier`` that
points at it, and the vertex groups listed in ``obj.pcaseg.rig_groups``. Nothing else is
touched: a user's own armature, modifiers, parent and vertex groups stay as they are.
Call these in Object Mode (``mesh_data.object_mode``).
"""

import bpy
import numpy as np
from mathutils import Matrix, Vector

from . import mesh_data, results

ARMATURE_MARK = "pcaseg_armature"  # custom property on PCASeg's armature object
MODIFIER_NAME = "PCASeg Armature"


def tree_of(obj):
    """(leaves, parent, joints, names) of the part tree Decompose left on obj: its nodes
    (obj.pcaseg.parts, by label, with the user's names and the joints) and the finest node
    of every face (the leaves attribute; the parts attribute for a result made before the
    part tree)."""
    mesh = obj.data
    nodes = sorted(obj.pcaseg.parts, key=lambda p: p.label)
    name = results.LEAF_ATTRIBUTE if results.LEAF_ATTRIBUTE in mesh.attributes \
        else results.PART_ATTRIBUTE
    leaves = results.face_values(mesh, name).astype(np.int64)
    parent = np.array([-1] + [max(p.parent, 0) for p in nodes[1:]], np.int64)
    # A node whose joint is not stored (radius 0: a hand edit moved it) has it measured.
    joints = [dict(centre=np.array(p.joint_centre) if p.joint_radius > 0 else np.full(3, np.nan),
                   radius=p.joint_radius) for p in nodes[1:]]
    if not any(j["radius"] > 0 for j in joints):
        joints = None  # not stored: measure the rings
    return leaves, parent, joints, [p.name for p in nodes]


def build(obj, tree=None, blend=None):
    """The core Rig of obj (mesh coordinates) for `tree` (leaves, parent, joints, names),
    default: the tree Decompose left on it."""
    from ..core.rig import build_rig

    arrays = mesh_data.read_object(obj)
    leaves, parent, joints, names = tree if tree is not None else tree_of(obj)
    return build_rig(arrays.vertices, arrays.corner_vertex, leaves, parent, joints, names,
                     blend=obj.pcaseg.blend_width if blend is None else blend,
                     face_sizes=arrays.face_size)


def create_armature(context, obj, tree=None, blend=None, rig=None):
    """Build PCASeg's armature for obj, replacing the one it made before; returns it."""
    rig = rig if rig is not None else build(obj, tree, blend)
    remove(obj)
    # The parts' hard vertex groups share the bones' names: the smooth ones replace them.
    for part in obj.pcaseg.parts:
        group = obj.vertex_groups.get(part.vertex_group) if part.vertex_group else None
        if group is not None:
            obj.vertex_groups.remove(group)
        part.vertex_group = ""
    names = write_weights(obj, rig)

    frame = _frame(rig)
    data = bpy.data.armatures.new(f"{obj.name} Rig")
    arm = bpy.data.objects.new(f"{obj.name} Rig", data)
    arm[ARMATURE_MARK] = obj.name
    for collection in obj.users_collection:
        collection.objects.link(arm)
    arm.parent = obj.parent  # next to the mesh in the user's hierarchy
    arm.matrix_world = obj.matrix_world @ frame
    arm.show_in_front = True
    _edit_bones(context, arm, rig, names, frame.inverted())

    if obj.parent is None:
        world = obj.matrix_world.copy()
        obj.parent = arm
        obj.matrix_parent_inverse = arm.matrix_world.inverted()
        obj.matrix_world = world
    modifier = obj.modifiers.new(MODIFIER_NAME, "ARMATURE")
    modifier.object = arm
    modifier.use_vertex_groups = True
    modifier.use_bone_envelopes = False
    _move_first(obj, modifier)
    obj.pcaseg.armature = arm
    obj.pcaseg.rig_modifier = modifier.name
    return arm


def write_weights(obj, rig):
    """One vertex group per bone, named as the bone, holding the rig's weights; replaces
    the groups PCASeg made before. Returns the names used (a user's own group of the same
    name keeps it, and the bone gets a numbered one)."""
    _remove_groups(obj)
    used = []
    for i, name in enumerate(rig.names):
        stem, suffix = (name[:-2], name[-2:]) if name.endswith((".L", ".R")) else (name, "")
        candidate, k = name, 1
        while candidate in obj.vertex_groups or candidate in used:
            k += 1
            candidate = f"{stem} {k}{suffix}"
        group = obj.vertex_groups.new(name=candidate)
        results.fill_group(group, rig.weights[:, i])
        used.append(group.name)
    obj.pcaseg.rig_groups = "\n".join(used)
    return used


def rename_node(obj, label, new):
    """Rename node `label`'s bone and skin-weight group (made by write_weights) after its
    part's new name, keeping a mirrored pair's .L/.R; returns the name used or None."""
    state = obj.pcaseg
    names = state.rig_groups.split("\n") if state.rig_groups else []
    if not 0 <= label < len(names):
        return None
    old = names[label]
    suffix = old[-2:] if old.endswith((".L", ".R")) and not new.endswith((".L", ".R")) else ""
    name, k = new + suffix, 1
    while name != old and (name in obj.vertex_groups or name in names):
        k += 1
        name = f"{new} {k}{suffix}"
    arm = state.armature
    bone = arm.data.bones.get(old) if arm is not None and arm.data is not None else None
    if bone is not None:
        bone.name = name  # Blender renames the groups of meshes the armature deforms, too
        name = bone.name
    group = obj.vertex_groups.get(old)
    if group is not None:
        group.name = name
    names[label] = name
    state.rig_groups = "\n".join(names)
    return name


def remove(obj):
    """Remove PCASeg's armature, modifier and skin weights from obj; True if there were."""
    state = obj.pcaseg
    found = False
    arm = state.armature
    modifier = obj.modifiers.get(state.rig_modifier) if state.rig_modifier else None
    if modifier is not None and modifier.type == "ARMATURE" and \
            (modifier.object is None or modifier.object == arm):
        obj.modifiers.remove(modifier)
        found = True
    if arm is not None and arm.get(ARMATURE_MARK) is not None:
        if obj.parent == arm:  # PCASeg parented it only if it had no parent
            world = obj.matrix_world.copy()
            obj.parent = None
            obj.matrix_world = world
        data = arm.data
        bpy.data.objects.remove(arm)
        if data is not None and data.users == 0:
            bpy.data.armatures.remove(data)
        found = True
    state.armature = None
    state.rig_modifier = ""
    found |= _remove_groups(obj)
    return found


def _remove_groups(obj):
    names = [n for n in obj.pcaseg.rig_groups.split("\n") if n]
    for name in names:
        group = obj.vertex_groups.get(name)
        if group is not None:
            obj.vertex_groups.remove(group)
    obj.pcaseg.rig_groups = ""
    return bool(names)


def _frame(rig):
    """The armature object's frame in mesh coordinates: origin at the root's head, X the
    mirror plane's normal (so that Blender's X-Axis Mirror and Symmetrize see the
    symmetry), Z along the root bone."""
    origin = Vector(rig.head[0].tolist())
    up = rig.tail[0] - rig.head[0]
    up = up / max(np.linalg.norm(up), 1e-300)
    if rig.mirror_plane is not None:
        x = rig.mirror_plane[:3]
        z = up - (up @ x) * x
        z = z / max(np.linalg.norm(z), 1e-300)
        y = np.cross(z, x)
        rotation = Matrix(np.stack([x, y, z], 1).tolist())
    else:
        rotation = Matrix.Identity(3)
    return Matrix.Translation(origin) @ rotation.to_4x4()


def _edit_bones(context, arm, rig, names, to_local):
    rot = to_local.to_3x3()
    layer = context.view_layer
    active = layer.objects.active
    layer.objects.active = arm  # mode_set acts on the view layer's active object
    with context.temp_override(active_object=arm, object=arm, selected_objects=[arm],
                               selected_editable_objects=[arm]):
        bpy.ops.object.mode_set(mode="EDIT")
        try:
            bones = []
            for i, name in enumerate(names):
                bone = arm.data.edit_bones.new(name)
                bone.head = to_local @ Vector(rig.head[i].tolist())
                bone.tail = to_local @ Vector(rig.tail[i].tolist())
                bone.align_roll(rot @ Vector(rig.z_axis[i].tolist()))
                bones.append(bone)
            for i, p in enumerate(rig.parent):
                if p >= 0:
                    bones[i].parent = bones[p]
                    bones[i].use_connect = bool(rig.connected[i])
        finally:
            bpy.ops.object.mode_set(mode="OBJECT")
            layer.objects.active = active


def _move_first(obj, modifier):
    """The armature deforms first, before the user's own modifiers (Subdivision etc.)."""
    index = list(obj.modifiers).index(modifier)
    if index and hasattr(obj.modifiers, "move"):  # Blender 4.0+
        obj.modifiers.move(index, 0)
