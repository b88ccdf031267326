"""Reading meshes: Object Mode (foreach_get) and Edit Mode (bmesh) give the core the same arrays."""

import bmesh
import numpy as np
import pytest

from conftest import bpy, creature_object, limbs_object, link


def _ngon_object():
    """Triangles, quads and an n-gon in one mesh."""
    verts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0), (3, 0.5, 0),
             (1.5, 2, 0), (0.5, 2.2, 0)]
    faces = [(0, 1, 2, 3), (1, 4, 5, 2), (4, 6, 5), (3, 2, 5, 7, 8)]
    mesh = bpy.data.meshes.new("Ngons")
    mesh.from_pydata(verts, [], faces)
    return link(mesh)


def _edit(obj):
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")


@pytest.mark.parametrize("make", [limbs_object, _ngon_object, creature_object])
def test_object_and_edit_mode_give_identical_arrays(addon, make):
    from pcaseg_addon.blender import mesh_data

    obj = make()
    a = mesh_data.read_object(obj)
    _edit(obj)
    b = mesh_data.read_object(obj)
    bpy.ops.object.mode_set(mode="OBJECT")
    assert a.vertices.dtype == b.vertices.dtype == np.float64
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.corner_vertex, b.corner_vertex)
    np.testing.assert_array_equal(a.face_start, b.face_start)
    # The arrays are the mesh's own polygons.
    expected = [list(p.vertices) for p in obj.data.polygons]
    got = [list(f) for f in np.split(a.corner_vertex, a.face_start[1:-1])]
    assert got == expected


def test_faces_are_a_2d_array_when_all_have_the_same_size(addon):
    from pcaseg_addon.blender import mesh_data

    quads = mesh_data.read_object(limbs_object()).faces()
    assert isinstance(quads, np.ndarray) and quads.shape[1] == 4
    mixed = mesh_data.read_object(_ngon_object()).faces()
    assert [len(f) for f in mixed] == [4, 4, 3, 5]


def test_edit_mode_reads_unsaved_edits(addon):
    from pcaseg_addon.blender import mesh_data

    obj = limbs_object()
    n_faces = len(obj.data.polygons)
    _edit(obj)
    bm = bmesh.from_edit_mesh(obj.data)
    bmesh.ops.triangulate(bm, faces=bm.faces[:10])
    bmesh.update_edit_mesh(obj.data)
    arrays = mesh_data.read_object(obj)
    assert arrays.n_faces == len(bm.faces) > n_faces
    assert len(obj.data.polygons) == n_faces  # the Object Mode data is still the old one
    bpy.ops.object.mode_set(mode="OBJECT")


def test_shape_keys_read_the_base_mesh_in_both_modes(addon):
    from pcaseg_addon.blender import mesh_data

    obj = limbs_object()
    base = mesh_data.read_object(obj).vertices
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Fat")
    co = np.empty(len(obj.data.vertices) * 3, np.float32)
    key.data.foreach_get("co", co)
    key.data.foreach_set("co", co * 1.5)
    key.value = 1.0
    obj.active_shape_key_index = 1
    arrays = mesh_data.read_object(obj)
    np.testing.assert_array_equal(arrays.vertices, base)
    assert any("shape keys" in n for n in arrays.messages)
    _edit(obj)
    np.testing.assert_allclose(mesh_data.read_object(obj).vertices, base)
    bpy.ops.object.mode_set(mode="OBJECT")


def test_modifiers_are_not_applied_and_said_so(addon):
    from pcaseg_addon.blender import mesh_data

    obj = limbs_object()
    obj.modifiers.new("Subdivision", "SUBSURF")
    arrays = mesh_data.read_object(obj)
    assert arrays.n_faces == len(obj.data.polygons)
    assert any("modifier" in n for n in arrays.messages)
