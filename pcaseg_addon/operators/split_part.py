import bpy
import numpy as np

from ..blender import edits, mesh_data, run


class PCASEG_OT_split_part(bpy.types.Operator):
    """Split the active part in two at the 3D cursor (or along the selected edge loop in Edit Mode), snapping the cut to the nearest closed loop around it"""

    bl_idname = "pcaseg.split_part"
    bl_label = "Split Part Here"
    bl_options = {"REGISTER", "UNDO"}

    part: bpy.props.IntProperty(name="Part", default=-1, min=-1,
                                description="Node to split (-1: the active part)")
    at: bpy.props.EnumProperty(
        name="At", default="AUTO",
        items=[("AUTO", "Automatic", "The selected edge loop in Edit Mode when there is one, "
                "else the 3D cursor"),
               ("CURSOR", "3D Cursor", "The ring through the 3D cursor, snapped to the nearest "
                "closed loop"),
               ("EDGES", "Selected Edges", "Exactly along the selected edge loop")])

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, edits.why_not_editable(context.active_object))

    def execute(self, context):
        from ..core import MeshError, editing

        obj = context.active_object
        node = edits.active_node(obj, self.part)
        loop = None
        if obj.mode == "EDIT":  # Object Mode's edge selection is not the user's to mean
            with mesh_data.object_mode(obj):
                loop = edits.selected_edges(obj)
        use_edges = self.at == "EDGES" or (self.at == "AUTO" and loop is not None and len(loop) >= 3)
        cursor = obj.matrix_world.inverted() @ context.scene.cursor.location
        band = obj.pcaseg.parameters().get("band_width")

        def change(tree):
            surface = edits.surface(obj)
            if use_edges:
                if loop is None or not len(loop):
                    raise MeshError("Select an edge loop around the part in Edit Mode first.")
                new = editing.split_along_edges(surface, tree, node, loop)
                how = "along the selected edges"
            else:
                if node == 0:
                    raise MeshError("The body splits along a selected edge loop only.")
                kwargs = {} if band is None else dict(band_width=band)
                new = editing.split_at_point(surface, tree, node, np.array(cursor), **kwargs)
                how = "at the 3D cursor"
            child = int(np.flatnonzero(new.origin == -1)[0])
            return new, f"split {tree.names[node]} {how} into it and {new.names[child]}", child

        return edits.apply_edit(self, obj, change)


classes = (PCASEG_OT_split_part,)
register, unregister = bpy.utils.register_classes_factory(classes)
