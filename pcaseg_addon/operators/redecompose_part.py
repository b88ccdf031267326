import bpy
import numpy as np

from ..blender import edits, mesh_data, run
from ..parameters import PANEL
from ..properties import PCASegSettings, parameter_properties


class PCASEG_OT_redecompose_part(bpy.types.Operator):
    """Decompose the active part again on its own, with its own settings (e.g. more depth to find the fingers of a hand); its sub-parts are replaced"""

    bl_idname = "pcaseg.redecompose_part"
    bl_label = "Re-decompose Part"
    bl_options = {"REGISTER", "UNDO"}

    part: bpy.props.IntProperty(name="Part", default=-1, min=-1,
                                description="Node to decompose again (-1: the active part)")

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, edits.why_not_editable(context.active_object))

    def invoke(self, context, event):
        """Start from the object's settings and let the user change them."""
        settings = context.active_object.pcaseg
        for name in self._parameter_names():
            setattr(self, name, getattr(settings, name))
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        layout = self.layout
        for p in PANEL:
            row = layout.row(align=True)
            if p.auto_toggle:
                row.prop(self, p.auto_toggle[0], text="Auto", toggle=True)
                sub = row.row(align=True)
                sub.enabled = not getattr(self, p.auto_toggle[0])
                sub.prop(self, p.name)
            else:
                row.prop(self, p.name)

    @staticmethod
    def _parameter_names():
        for p in PANEL:
            if p.auto_toggle:
                yield p.auto_toggle[0]
            yield p.name

    def execute(self, context):
        from ..core import editing

        obj = context.active_object
        node = edits.active_node(obj, self.part)
        params = PCASegSettings.parameters(self)  # the same table, read off the operator

        def change(tree):
            arrays = mesh_data.read_object(obj)
            new, result = editing.redecompose(arrays.vertices, arrays.corner_vertex,
                                              arrays.face_size, tree, node, **params)
            found = int(np.count_nonzero(new.origin == -1))
            note = f"decomposed {tree.names[node]} again: {found} sub-parts"
            return new, note, int(np.flatnonzero(new.origin == node)[0])

        return edits.apply_edit(self, obj, change)


# The parameters of Decompose, as properties of the operator (the dialog and the redo panel).
PCASEG_OT_redecompose_part.__annotations__ = {**parameter_properties(),
                                              **PCASEG_OT_redecompose_part.__annotations__}
classes = (PCASEG_OT_redecompose_part,)
register, unregister = bpy.utils.register_classes_factory(classes)
