import bpy
import numpy as np

from ..blender import mesh_data, results, run
from .select_part import set_face_selection


class PCASEG_OT_split_parts(bpy.types.Operator):
    """Copy a part's own faces and each of its sub-parts into separate objects (for the body:
each part); the original object is kept as it is"""

    bl_idname = "pcaseg.split_parts"
    bl_label = "Split Parts"
    bl_options = {"REGISTER", "UNDO"}

    node: bpy.props.IntProperty(name="Part", default=0, min=0,
                                description="Node of the part tree to split (0 is the body)")

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, run.why_no_result(context.active_object))

    def execute(self, context):
        obj = context.active_object
        with mesh_data.object_mode(obj):
            pieces = split_parts(context, obj, self.node)
        self.report({"INFO"}, f"Split {obj.name} into {len(pieces)} objects")
        return {"FINISHED"}


def split_parts(context, obj, node=0):
    """New objects: the node's own faces, and one per child of the node with all its
    sub-parts, named "<object> <part>"; returns them (the node's own first). For the body
    (node 0) that is the body and every part."""
    parts = obj.pcaseg.parts
    node = min(max(int(node), 0), len(parts) - 1)
    children = [p.label for p in parts if p.parent == node]
    if results.LEAF_ATTRIBUTE not in obj.data.attributes and node == 0:
        children = [p.label for p in parts[1:]]  # a result from before the part tree
    rest = obj.copy()
    rest.data = obj.data.copy()
    rest.pcaseg.parts.clear()
    rest.pcaseg.has_result = False
    for collection in obj.users_collection:
        collection.objects.link(rest)
    parent = np.array([p.parent for p in parts], np.int64)

    def faces_of(n):
        """Faces of node n's subtree in `rest` as it is now (the attributes travel along)."""
        mesh = rest.data
        if results.LEAF_ATTRIBUTE in mesh.attributes:
            leaves = results.face_values(mesh, results.LEAF_ATTRIBUTE)
            return results.in_subtree(parent, n)[leaves] if n else np.ones(len(leaves), bool)
        return results.face_values(mesh, results.PART_ATTRIBUTE) == n

    outside = ~faces_of(node)
    if outside.any():
        _separate(context, rest, outside, delete=True)
    pieces = []
    for child in children:
        for piece in _separate(context, rest, faces_of(child)):
            piece.name = f"{obj.name} {parts[child].name}"
            pieces.append(piece)
    rest.name = f"{obj.name} {parts[node].name}"
    for piece in [rest] + pieces:
        piece.select_set(False)
    return [rest] + pieces


def _separate(context, rest, faces, delete=False):
    """Separate (or delete) the selected faces of `rest` with Blender's own operators,
    which keep every UV map, attribute and vertex group; returns the new objects."""
    set_face_selection(rest.data, faces)
    before = set(bpy.data.objects)
    tools = context.tool_settings
    mode = tuple(tools.mesh_select_mode)
    # Face select mode: in vertex mode Edit Mode would also select every face whose
    # corners are all selected, a row of faces beyond the border.
    tools.mesh_select_mode = (False, False, True)
    try:
        with context.temp_override(active_object=rest, object=rest, selected_objects=[rest],
                                   selected_editable_objects=[rest]):
            bpy.ops.object.mode_set(mode="EDIT")
            if delete:
                bpy.ops.mesh.delete(type="FACE")
            else:
                bpy.ops.mesh.separate(type="SELECTED")
            bpy.ops.object.mode_set(mode="OBJECT")
    finally:
        tools.mesh_select_mode = mode
    return list(set(bpy.data.objects) - before)


classes = (PCASEG_OT_split_parts,)
register, unregister = bpy.utils.register_classes_factory(classes)
