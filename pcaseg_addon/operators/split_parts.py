import bmesh
import bpy
import numpy as np

from ..blender import display, results, run


class PCASEG_OT_split_parts(bpy.types.Operator):
    """Copy each part into a separate object (the original object is kept as it is)"""

    bl_idname = "pcaseg.split_parts"
    bl_label = "Split Parts"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, run.why_no_result(context.active_object))

    def execute(self, context):
        obj = context.active_object
        pieces = split_parts(obj)
        self.report({"INFO"}, f"Split {obj.name} into {len(pieces)} objects")
        return {"FINISHED"}


def _source_bmesh(obj):
    """A bmesh copy of obj's mesh as the user sees it (unsaved Edit Mode edits included).
    Only read from: the original mesh, its mode and its selection are left alone."""
    if obj.mode == "EDIT":
        return bmesh.from_edit_mesh(obj.data).copy()
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    return bm


def split_parts(obj):
    """New objects, one per part, named "<object> <part>"; returns them (body first).

    Each is a copy of obj (modifiers, materials, vertex groups, attributes, UVs, shape
    keys) whose mesh is a copy of obj's with the other parts' faces deleted. obj itself
    is never changed, whatever its mode or selection.
    """
    names = {p.label: p.name for p in obj.pcaseg.parts}
    source = _source_bmesh(obj)
    try:
        layer = source.faces.layers.int.get(results.PART_ATTRIBUTE)
        if layer is None:
            return []
        labels = np.fromiter((f[layer] for f in source.faces), np.int64, len(source.faces))
        source.faces.ensure_lookup_table()
        pieces = []
        for label in sorted(names):
            if not np.any(labels == label):
                continue
            bm = source.copy()
            bm.faces.ensure_lookup_table()
            faces = bm.faces
            bmesh.ops.delete(bm, geom=[faces[i] for i in np.flatnonzero(labels != label)],
                             context="FACES")
            if label != 0:  # loose vertices and edges stay with the body only
                loose = [v for v in bm.verts if not v.link_faces]
                if loose:
                    bmesh.ops.delete(bm, geom=loose, context="VERTS")
            mesh = obj.data.copy()  # materials, shape keys, custom properties
            bm.to_mesh(mesh)
            bm.free()
            pieces.append(_new_object(obj, mesh, f"{obj.name} {names[label]}"))
    finally:
        source.free()
    return pieces


def _new_object(obj, mesh, name):
    """A copy of obj holding mesh, in obj's collections, unselected, without PCASeg's
    result or viewport display (those belong to the original)."""
    piece = obj.copy()
    piece.data = mesh
    mesh.name = piece.name = name
    state = piece.pcaseg
    state.parts.clear()
    state.has_result = False
    state["display"] = 0
    display.remove_attribute(mesh, state)
    state.saved_shading = ""
    for collection in obj.users_collection:
        collection.objects.link(piece)
    piece.select_set(False)
    return piece


classes = (PCASEG_OT_split_parts,)
register, unregister = bpy.utils.register_classes_factory(classes)
