import bpy
import numpy as np

from ..blender import edits, mesh_data, run


class PCASEG_OT_assign_to_part(bpy.types.Operator):
    """Give the selected faces to the active part (or to a new part), the new border smoothed"""

    bl_idname = "pcaseg.assign_to_part"
    bl_label = "Assign to Part"
    bl_options = {"REGISTER", "UNDO"}

    part: bpy.props.IntProperty(name="Part", default=-1, min=-1,
                                description="Node to give the faces to (-1: the active part)")
    new_part: bpy.props.BoolProperty(name="New Part",
                                     description="Make the faces a new part of the body")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        reason = edits.why_not_editable(obj)
        if reason is None and obj.mode != "EDIT":
            reason = "Select the faces in Edit Mode first"
        return run.allowed(cls, reason)

    def execute(self, context):
        from ..core import editing

        obj = context.active_object
        with mesh_data.object_mode(obj):
            faces = edits.selected_faces(obj)
        node = None if self.new_part else edits.active_node(obj, self.part)

        def change(tree):
            new = editing.assign(tree, faces, node, surface=edits.surface(obj))
            if node is None:
                target = int(np.flatnonzero(new.origin == -1)[0])
                where = f"a new part, {new.names[target]}"
            else:
                target, where = int(np.flatnonzero(new.origin == node)[0]), tree.names[node]
            return new, f"assigned {int(faces.sum())} faces to {where}", target

        return edits.apply_edit(self, obj, change)


classes = (PCASEG_OT_assign_to_part,)
register, unregister = bpy.utils.register_classes_factory(classes)
