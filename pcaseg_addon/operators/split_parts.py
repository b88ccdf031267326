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
    if source.faces.layers.int.get(results.PART_ATTRIBUTE) is None:
        source.free()
        return []
    pieces = []
    for label, bm in _split(source, sorted(names)):
        if label != 0:  # loose vertices and edges stay with the body only
            loose = [v for v in bm.verts if not v.link_faces]
            if loose:
                bmesh.ops.delete(bm, geom=loose, context="VERTS")
        mesh = obj.data.copy()  # materials, shape keys, custom properties
        bm.to_mesh(mesh)
        bm.free()
        pieces.append(_new_object(obj, mesh, f"{obj.name} {names[label]}"))
    return pieces


def _split(bm, labels):
    """Yield (label, bmesh of that label's faces) for each label with faces, consuming bm.

    Halving the set of labels at each step (a copy keeps one half, bm the other) costs
    about faces x log2(parts) instead of faces x parts for one copy per part."""
    layer = bm.faces.layers.int[results.PART_ATTRIBUTE]
    face_labels = np.fromiter((f[layer] for f in bm.faces), np.int64, len(bm.faces))
    labels = [k for k in labels if np.any(face_labels == k)]
    if len(labels) <= 1:
        if labels:
            yield labels[0], bm
        else:
            bm.free()
        return
    first, second = labels[:len(labels) // 2], labels[len(labels) // 2:]
    other = bm.copy()
    for half, mesh in ((first, bm), (second, other)):
        mesh.faces.ensure_lookup_table()
        faces = mesh.faces
        drop = np.flatnonzero(~np.isin(face_labels, half))
        bmesh.ops.delete(mesh, geom=[faces[i] for i in drop], context="FACES")
    yield from _split(bm, first)
    yield from _split(other, second)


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
