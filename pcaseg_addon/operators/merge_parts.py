import bpy
import numpy as np

from ..blender import edits, mesh_data, run


class PCASEG_OT_merge_parts(bpy.types.Operator):
    """Make parts one: in Edit Mode the parts of the selected faces, else the active part into its parent"""

    bl_idname = "pcaseg.merge_parts"
    bl_label = "Merge Parts"
    bl_options = {"REGISTER", "UNDO"}

    parts: bpy.props.StringProperty(
        name="Parts", description="Nodes to merge, e.g. \"2, 5\" (one node: into its parent; "
        "empty: the parts of the selected faces in Edit Mode, else the active part)")

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, edits.why_not_editable(context.active_object))

    def execute(self, context):
        from ..core import MeshError, editing

        obj = context.active_object
        try:
            nodes = [int(x) for x in self.parts.replace(",", " ").split()]
        except ValueError:
            self.report({"ERROR"}, f"Parts must be node numbers, got {self.parts!r}")
            return {"CANCELLED"}
        if not nodes and obj.mode == "EDIT":
            with mesh_data.object_mode(obj):
                chosen = edits.selected_faces(obj)
                if chosen.any():
                    nodes = np.unique(edits.read_tree(obj).leaves[chosen]).tolist()
        if not nodes:
            nodes = [edits.active_node(obj)]

        def change(tree):
            if max(nodes) >= len(tree.parent) or min(nodes) < 0:
                raise MeshError(f"This result has nodes 0 to {len(tree.parent) - 1}.")
            merged = editing.merge(tree, nodes)
            names = [tree.names[n] for n in sorted(set(nodes))]
            if len(names) == 1:
                names.insert(0, tree.names[tree.parent[nodes[0]]])
            target = min(set(nodes)) if len(set(nodes)) > 1 else int(tree.parent[nodes[0]])
            new = int(np.flatnonzero(merged.origin == target)[0])
            return merged, f"merged {', '.join(names[1:])} into {names[0]}", new

        return edits.apply_edit(self, obj, change)


classes = (PCASEG_OT_merge_parts,)
register, unregister = bpy.utils.register_classes_factory(classes)
