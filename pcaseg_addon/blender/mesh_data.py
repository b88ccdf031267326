"""Mesh arrays out of Blender: foreach_get in Object Mode, bmesh in Edit Mode.

Both routes give the core the same arrays (a test checks it). Nothing here
changes the user's mesh.
"""

import contextlib
from dataclasses import dataclass

import bmesh
import bpy
import numpy as np

from ..core.mesh import PolygonMesh, flatten_faces


@dataclass
class MeshArrays(PolygonMesh):
    """A mesh's polygons as the core stores them, in Blender's vertex and face order;
    `messages` holds what the user should know about the input."""

    def faces(self):
        """Faces in the form decompose() takes: one (m, k) array when all have k corners."""
        sizes = self.face_size
        if len(sizes) and np.all(sizes == sizes[0]):
            return self.corner_vertex.reshape(-1, int(sizes[0]))
        return np.split(self.corner_vertex, self.face_start[1:-1])

    @classmethod
    def of_faces(cls, vertices, faces):
        """MeshArrays of vertices and faces (an (m, k) array or a list of polygons)."""
        return cls(np.asarray(vertices, np.float64), *flatten_faces(faces))


def _arrays(mesh, positions=None):
    """Arrays of an Object Mode mesh (or a temporary copy of an edit mesh)."""
    n, m, c = len(mesh.vertices), len(mesh.polygons), len(mesh.loops)
    if positions is None:
        positions = np.empty(n * 3, np.float32)
        mesh.vertices.foreach_get("co", positions)
    loop_start = np.empty(m, np.int32)
    mesh.polygons.foreach_get("loop_start", loop_start)
    corner_vert = mesh.attributes.get(".corner_vert") if bpy.app.version >= (4, 0, 0) else None
    if corner_vert is not None:
        # From 4.0 each face's corners follow the previous face's, and the corners' vertices
        # are an attribute (read at twice the speed of the loops' vertex_index).
        loop_vertex = np.empty(c, np.int32)
        corner_vert.data.foreach_get("value", loop_vertex)
        face_start = np.append(loop_start, c).astype(np.int64)
        return MeshArrays(positions.reshape(-1, 3).astype(np.float64),
                          loop_vertex.astype(np.int64), face_start)
    loop_total = np.empty(m, np.int32)
    mesh.polygons.foreach_get("loop_total", loop_total)
    loop_vertex = np.empty(c, np.int32)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    face_start = np.zeros(m + 1, np.int64)
    np.cumsum(loop_total, out=face_start[1:])
    # Each face's loops are contiguous but not necessarily in face order (Blender < 4.0).
    corner = np.repeat(loop_start.astype(np.int64) - face_start[:-1], loop_total) + np.arange(c)
    return MeshArrays(positions.reshape(-1, 3).astype(np.float64),
                      loop_vertex[corner].astype(np.int64), face_start)


def _basis_positions(mesh):
    """Positions of the reference shape key (the base mesh), or None without shape keys."""
    key = mesh.shape_keys
    if key is None or key.reference_key is None:
        return None
    positions = np.empty(len(mesh.vertices) * 3, np.float32)
    key.reference_key.data.foreach_get("co", positions)
    return positions


def read_object(obj):
    """MeshArrays of a mesh object's base mesh (no modifiers, no shape keys applied)."""
    mesh = obj.data
    if obj.mode == "EDIT":
        arrays = _read_edit_mesh(obj)
    else:
        arrays = _arrays(mesh, _basis_positions(mesh))
    if mesh.shape_keys is not None and len(mesh.shape_keys.key_blocks) > 1:
        arrays.messages.append(f"{obj.name} has {len(mesh.shape_keys.key_blocks) - 1} shape keys: "
                            "the base mesh was decomposed.")
    modifiers = [md for md in obj.modifiers if md.show_viewport]
    if modifiers:
        arrays.messages.append(f"{obj.name} has {len(modifiers)} modifier(s): the mesh before "
                            "modifiers was decomposed.")
    return arrays


def _read_edit_mesh(obj):
    """Read the edit mesh, unsaved edits included, through bmesh."""
    bm = bmesh.from_edit_mesh(obj.data)
    # bmesh has no bulk access: copy it into a throw-away mesh and foreach_get that.
    tmp = bpy.data.meshes.new("~pcaseg-read")
    try:
        bm.to_mesh(tmp)
        arrays = _arrays(tmp)
    finally:
        bpy.data.meshes.remove(tmp)
    key = obj.data.shape_keys
    if key is not None and key.reference_key is not None and obj.active_shape_key_index != 0:
        # Edit Mode shows the active shape key; the base mesh is the reference key's layer.
        # Rare, so a per-vertex read is acceptable here.
        layer = bm.verts.layers.shape.get(key.reference_key.name)
        if layer is not None:
            arrays.vertices = np.array([v[layer] for v in bm.verts], np.float64).reshape(-1, 3)
    return arrays


def new_object(name, arrays):
    """A new mesh object of `arrays` (MeshArrays), faces in their order, linked to the scene;
    returns (object, kept) where kept marks the faces Blender can hold (at least 3
    distinct vertices)."""
    flat, sizes, face_of = arrays.corner_vertex, arrays.face_size, arrays.corner_face
    # A face with a repeated vertex has fewer distinct corners than corners.
    order = np.lexsort((flat, face_of))
    dup = np.zeros(len(flat), bool)
    dup[order[1:]] = (flat[order[1:]] == flat[order[:-1]]) & (face_of[order[1:]] == face_of[order[:-1]])
    kept = (sizes >= 3) & (np.bincount(face_of, weights=dup, minlength=len(sizes)) == 0)
    flat, sizes = flat[np.repeat(kept, sizes)], sizes[kept]
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32)

    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(arrays.vertices))
    mesh.vertices.foreach_set("co", arrays.vertices.astype(np.float32).reshape(-1))
    mesh.loops.add(len(flat))
    mesh.loops.foreach_set("vertex_index", flat.astype(np.int32))
    mesh.polygons.add(len(sizes))
    mesh.polygons.foreach_set("loop_start", starts)
    if bpy.app.version < (4, 0, 0):  # from 4.0 the sizes follow from loop_start
        mesh.polygons.foreach_set("loop_total", sizes.astype(np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj, kept


def loop_faces(mesh):
    """Face index of every loop of an Object Mode mesh, in loop order."""
    m, c = len(mesh.polygons), len(mesh.loops)
    starts = np.empty(m, np.int64)
    totals = np.empty(m, np.int64)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    within = np.arange(c) - np.repeat(np.cumsum(totals) - totals, totals)
    out = np.empty(c, np.int64)
    out[np.repeat(starts, totals) + within] = np.repeat(np.arange(m), totals)
    return out


@contextlib.contextmanager
def object_mode(obj):
    """Leave Edit Mode (saving the edit mesh into the mesh) for the block, then go back."""
    if obj.mode != "EDIT":
        yield
        return
    with _override(obj):
        bpy.ops.object.mode_set(mode="OBJECT")
    try:
        yield
    finally:
        with _override(obj):
            bpy.ops.object.mode_set(mode="EDIT")


def _override(obj):
    """Context in which mode_set acts on obj, from an operator or from a script."""
    return bpy.context.temp_override(object=obj, active_object=obj)
