import bpy

from ..blender import mesh_data, rigging, run


class PCASEG_OT_create_armature(bpy.types.Operator):
    """Build an armature from the parts (a bone per part, joints where parts meet) with smooth skin weights, replacing the one PCASeg made before"""

    bl_idname = "pcaseg.create_armature"
    bl_label = "Create Armature"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, run.why_no_result(context.active_object))

    def execute(self, context):
        from ..core import MeshError

        obj = context.active_object
        try:
            with mesh_data.object_mode(obj):
                arm = rigging.create_armature(context, obj)
        except MeshError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        names = [b.name for b in arm.data.bones]
        paired = sum(n.endswith((".L", ".R")) for n in names)
        self.report({"INFO"}, f"{arm.name}: {len(names)} bones"
                    + (f", {paired // 2} mirrored pairs" if paired else ""))
        return {"FINISHED"}


classes = (PCASEG_OT_create_armature,)
register, unregister = bpy.utils.register_classes_factory(classes)
