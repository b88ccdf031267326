import bpy
import numpy as np

from ..blender import display, edits, mesh_data, run

# Offset per pixel of mouse movement, in ring radii (a 200-pixel drag: one radius).
PER_PIXEL = 1.0 / 200.0


class PCASEG_OT_move_cut(bpy.types.Operator):
    """Slide the active part's border towards its tip or into its parent, along rings of equal geodesic distance (drag, click to confirm)"""

    bl_idname = "pcaseg.move_cut"
    bl_label = "Move Cut"
    bl_options = {"REGISTER", "UNDO", "BLOCKING"}

    part: bpy.props.IntProperty(name="Part", default=-1, min=-1,
                                description="Node whose border moves (-1: the active part)")
    offset: bpy.props.FloatProperty(
        name="Offset", default=0.0, soft_min=-3.0, soft_max=3.0,
        description="How far the border moves, in radii of the ring where the part meets its "
        "parent: + towards the tip, - into the parent")

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, edits.why_not_editable(context.active_object))

    def _prepare(self, obj):
        from ..core import editing

        self._node = edits.active_node(obj, self.part)
        self._tree = edits.read_tree(obj)
        self._ring = editing.rings(edits.surface(obj), self._tree, self._node)
        self._corners = display.topology(obj.data)

    def execute(self, context):
        from ..core import MeshError, editing

        obj = context.active_object
        node = edits.active_node(obj, self.part)
        offset = self.offset

        def change(tree):
            ring = editing.rings(edits.surface(obj), tree, node)
            new = editing.move_cut(tree, ring, offset)
            if node not in new.origin.tolist():
                raise MeshError(f"That would leave nothing of {tree.names[node]}; use Merge "
                                "Parts to remove it.")
            note = f"moved the cut of {tree.names[node]} by {offset:+.2f} radii"
            return new, note, int(np.flatnonzero(new.origin == node)[0])

        return edits.apply_edit(self, obj, change)

    def invoke(self, context, event):
        from ..core import MeshError

        if context.window is None or bpy.app.background:
            return self.execute(context)
        obj = context.active_object
        try:
            with mesh_data.object_mode(obj):
                self._prepare(obj)
        except MeshError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._x, self._start = event.mouse_x, self.offset
        self._obj = obj
        self._editing = obj.mode == "EDIT"
        if self._editing:
            bpy.ops.object.mode_set(mode="OBJECT")  # the live cut writes the mesh directly
        context.window_manager.modal_handler_add(self)
        self._update(context)
        return {"RUNNING_MODAL"}

    def _update(self, context):
        from ..core import editing

        leaves = editing.cut_leaves(self._tree, self._ring, self.offset)
        edits.preview(self._obj, leaves, self._tree, self._corners)
        context.area.header_text_set(
            f"Move Cut of {self._tree.names[self._node]}: {self.offset:+.2f} radii   "
            "(drag; click or Enter: confirm, right-click or Esc: cancel)")

    def modal(self, context, event):
        if event.type == "MOUSEMOVE":
            step = PER_PIXEL * (0.1 if event.shift else 1.0)
            self.offset = self._start + (event.mouse_x - self._x) * step
            self._update(context)
        elif event.type in {"LEFTMOUSE", "RET", "NUMPAD_ENTER"} and event.value == "PRESS":
            return self._end(context, True)
        elif event.type in {"RIGHTMOUSE", "ESC"} and event.value == "PRESS":
            return self._end(context, False)
        return {"RUNNING_MODAL"}

    def _end(self, context, confirm):
        context.area.header_text_set(None)
        edits.preview(self._obj, self._tree.leaves, self._tree)  # as it was
        try:
            if not confirm:
                return {"CANCELLED"}
            result = self.execute(context)
            return result
        finally:
            if self._editing:
                bpy.ops.object.mode_set(mode="EDIT")


classes = (PCASEG_OT_move_cut,)
register, unregister = bpy.utils.register_classes_factory(classes)
