import bpy

from ..blender import edits, mesh_data, run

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

    def execute(self, context):
        # The same steps as the panel's Cut slider: one live step, then every output.
        from ..core import MeshError

        obj = context.active_object
        node = edits.active_node(obj, self.part)
        try:
            with mesh_data.object_mode(obj):
                if node == 0:
                    raise MeshError("Choose a part in the list: the body has no border of its own.")
                edits.finish_cut(obj)
                start = obj.pcaseg.parts[node].cut_offset
                edits.slide_cut(obj, node, start + self.offset)
                note = edits.cut_note(obj.pcaseg.cut_part, obj.pcaseg.cut_pending)
                if not edits.finish_cut(obj):
                    return {"CANCELLED"}
        except MeshError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, note)
        return {"FINISHED"}

    def invoke(self, context, event):
        from ..core import MeshError

        if context.window is None or bpy.app.background:
            return self.execute(context)
        obj = context.active_object
        self._node = edits.active_node(obj, self.part)
        self._editing = obj.mode == "EDIT"
        if self._editing:
            bpy.ops.object.mode_set(mode="OBJECT")  # the live cut writes the mesh directly
        try:
            if self._node == 0:
                raise MeshError("Choose a part in the list: the body has no border of its own.")
            edits.finish_cut(obj)
            self._start = obj.pcaseg.parts[self._node].cut_offset
            edits.slide_cut(obj, self._node, self._start)  # the press: rings measured
        except MeshError as exc:
            self.report({"ERROR"}, str(exc))
            if self._editing:
                bpy.ops.object.mode_set(mode="EDIT")
            return {"CANCELLED"}
        self._x, self._obj = event.mouse_x, obj
        self._name = obj.pcaseg.parts[self._node].name
        context.window_manager.modal_handler_add(self)
        self._update(context)
        return {"RUNNING_MODAL"}

    def _update(self, context):
        from ..core import MeshError

        try:
            edits.slide_cut(self._obj, self._node, self._start + self.offset)
        except MeshError:
            pass  # no further: the border stays at the last step that left the part faces
        context.area.header_text_set(
            f"Move Cut of {self._name}: {self.offset:+.2f} radii   "
            "(drag; click or Enter: confirm, right-click or Esc: cancel)")

    def modal(self, context, event):
        if event.type == "MOUSEMOVE":
            step = PER_PIXEL * (0.1 if event.shift else 1.0)
            self.offset = (event.mouse_x - self._x) * step
            self._update(context)
        elif event.type in {"LEFTMOUSE", "RET", "NUMPAD_ENTER"} and event.value == "PRESS":
            return self._end(context, True)
        elif event.type in {"RIGHTMOUSE", "ESC"} and event.value == "PRESS":
            return self._end(context, False)
        return {"RUNNING_MODAL"}

    def _end(self, context, confirm):
        context.area.header_text_set(None)
        try:
            if not confirm:
                edits.slide_cut(self._obj, self._node, self._start)  # as it was
                return {"CANCELLED"}
            self.offset = self._obj.pcaseg.parts[self._node].cut_offset - self._start
            return {"FINISHED"} if edits.finish_cut(self._obj) else {"CANCELLED"}
        finally:
            if self._editing:
                bpy.ops.object.mode_set(mode="EDIT")


classes = (PCASEG_OT_move_cut,)
register, unregister = bpy.utils.register_classes_factory(classes)
