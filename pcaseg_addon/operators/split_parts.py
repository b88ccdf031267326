import bmesh
import bpy
import numpy as np

from ..blender import display, results, run


class PCASEG_OT_split_parts(bpy.types.Operator):
    """Copy a part's own faces and each of its sub-parts into separate objects (for the body:
each part); the original object is kept as it is"""

    bl_idname = "pcaseg.split_parts"
    bl_label = "Split Parts"
    bl_options = {"REGISTER", "UNDO"}

    node: bpy.props.IntProperty(name="Part", default=0, min=0,
                                description="Node of the part tree to split (0 is the body)")

    @classmethod
    def poll(cls, context):
        return run.allowed(cls, run.why_no_result(context.active_object))

    def execute(self, context):
        obj = context.active_object
        pieces = split_parts(obj, self.node)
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


def _piece_of_faces(parts, node, face_leaf, has_tree):
    """(n_faces,) which new object each face goes to: `node` for the node's own faces, a
    child's label for that child's subtree, -1 for faces outside the node."""
    if not has_tree:  # a result from before the part tree: the leaves are the parts
        return face_leaf if node == 0 else np.where(face_leaf == node, node, -1)
    parent = np.array([p.parent for p in parts], np.int64)
    key = np.full(len(face_leaf), -1, np.int64)
    key[results.in_subtree(parent, node)[face_leaf] if node else slice(None)] = node
    for child in np.flatnonzero(parent == node):
        key[results.in_subtree(parent, child)[face_leaf]] = child
    return key


def split_parts(obj, node=0):
    """New objects: the node's own faces, and one per child of the node with all its
    sub-parts, named "<object> <part>"; returns them (the node's own first). For the body
    (node 0) that is the body and every part.

    Each is a copy of obj (modifiers, materials, vertex groups, attributes, UVs, shape
    keys) whose mesh is a copy of obj's without the other faces. obj itself is never
    changed, whatever its mode or selection.
    """
    parts = obj.pcaseg.parts
    if not len(parts):
        return []
    node = min(max(int(node), 0), len(parts) - 1)
    source = _source_bmesh(obj)
    layers = source.faces.layers.int
    has_tree = layers.get(results.LEAF_ATTRIBUTE) is not None
    layer = layers.get(results.LEAF_ATTRIBUTE if has_tree else results.PART_ATTRIBUTE)
    if layer is None:
        source.free()
        return []
    face_leaf = np.fromiter((f[layer] for f in source.faces), np.int64, len(source.faces))
    key = _piece_of_faces(parts, node, face_leaf, has_tree)
    # The piece of every face rides along in a layer of its own while the copies are cut.
    piece_layer = layers.new("pcaseg_split_piece")
    for face, k in zip(source.faces, key.tolist()):
        face[piece_layer] = k
    order = [node] + [int(k) for k in np.unique(key) if k not in (-1, node)]
    pieces = []
    for label, bm in _split(source, order):
        bm.faces.layers.int.remove(bm.faces.layers.int["pcaseg_split_piece"])
        if label != 0:  # loose vertices and edges stay with the body only
            loose = [v for v in bm.verts if not v.link_faces]
            if loose:
                bmesh.ops.delete(bm, geom=loose, context="VERTS")
        mesh = obj.data.copy()  # materials, shape keys, custom properties
        bm.to_mesh(mesh)
        bm.free()
        pieces.append(_new_object(obj, mesh, f"{obj.name} {parts[label].name}"))
    return pieces


def _split(bm, keys):
    """Yield (key, bmesh of that key's faces) for each key with faces, consuming bm.

    Halving the set of keys at each step (a copy keeps one half, bm the other) costs
    about faces x log2(pieces) instead of faces x pieces for one copy per piece."""
    layer = bm.faces.layers.int["pcaseg_split_piece"]
    face_keys = np.fromiter((f[layer] for f in bm.faces), np.int64, len(bm.faces))
    keys = [k for k in keys if np.any(face_keys == k)]
    if not keys:
        bm.free()
        return
    if len(keys) == 1:
        _keep(bm, face_keys, keys)
        yield keys[0], bm
        return
    first, second = keys[:len(keys) // 2], keys[len(keys) // 2:]
    other = bm.copy()
    _keep(bm, face_keys, first)
    _keep(other, face_keys, second)
    yield from _split(bm, first)
    yield from _split(other, second)


def _keep(bm, face_keys, keys):
    """Delete from bm every face whose key is not in keys (face_keys in bm's face order)."""
    drop = np.flatnonzero(~np.isin(face_keys, keys))
    if len(drop):
        bm.faces.ensure_lookup_table()
        faces = bm.faces
        bmesh.ops.delete(bm, geom=[faces[i] for i in drop], context="FACES")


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
