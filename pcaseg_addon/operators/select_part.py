import bpy
import numpy as np

from ..blender import edits, mesh_data, results, run


def set_face_selection(mesh, faces):
    """Select exactly `faces` (a bool per face) with their edges and vertices (Object Mode),
    so that the selection Edit Mode sees is consistent."""
    corner_vertex = np.empty(len(mesh.loops), np.int32)
    corner_edge = np.empty(len(mesh.loops), np.int32)
    mesh.loops.foreach_get("vertex_index", corner_vertex)
    mesh.loops.foreach_get("edge_index", corner_edge)
    corner_selected = faces[mesh_data.loop_faces(mesh)]
    verts = np.zeros(len(mesh.vertices), bool)
    verts[corner_vertex[corner_selected]] = True
    edges = np.zeros(len(mesh.edges), bool)
    edges[corner_edge[corner_selected]] = True
    broken = mesh.attributes.get(".select_edge")
    if broken is not None and broken.data_type != "BOOLEAN":
        # bpy 5.0.1's Mesh.from_pydata leaves it INT32_2D, and writing the edges'
        # selection then crashes Blender; it is only the selection: made anew.
        mesh.attributes.remove(broken)
    mesh.polygons.foreach_set("select", faces)
    mesh.vertices.foreach_set("select", verts)
    mesh.edges.foreach_set("select", edges)


class PCASEG_OT_select_part(bpy.types.Operator):
    """Select the faces of a part and its sub-parts in Edit Mode"""

    bl_idname = "pcaseg.select_part"
    bl_label = "Select Part"
    bl_options = {"REGISTER", "UNDO"}

    part: bpy.props.IntProperty(name="Part", description="Node of the part tree (0 is the body, "
                                "1.. the parts as in pcaseg_part, then their sub-parts)",
                                default=0, min=0)
    extend: bpy.props.BoolProperty(name="Extend", description="Add to the current selection")

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, run.why_no_result(context.active_object))

    def execute(self, context):
        obj = context.active_object
        with mesh_data.object_mode(obj):
            mesh = obj.data
            faces = results.subtree_faces(obj, self.part)
            count = int(np.count_nonzero(faces))
            if self.extend:
                faces |= edits.selected_faces(obj)
            set_face_selection(mesh, faces)
        if obj.mode != "EDIT":
            bpy.ops.object.mode_set(mode="EDIT")
        context.tool_settings.mesh_select_mode = (False, False, True)
        self.report({"INFO"}, f"Selected {count} faces")
        return {"FINISHED"}


classes = (PCASEG_OT_select_part,)
register, unregister = bpy.utils.register_classes_factory(classes)
