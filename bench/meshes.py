"""Mesh files for the benchmarks: .off by pcaseg_addon.psb_io, every other format through
Blender's own importer (the bpy module, or the Blender running the script)."""

from pathlib import Path


def read_mesh(path):
    """(vertices, faces) of a mesh file, faces as decompose() takes them."""
    from pcaseg_addon import psb_io

    if Path(path).suffix.lower() == ".off":
        return psb_io.read_off(path)
    from pcaseg_addon.blender import mesh_data

    arrays = mesh_data.read_object(import_object(path))
    return arrays.vertices, arrays.faces()


def import_object(path):
    """The one mesh object of a file, imported into an empty scene."""
    import bpy

    from pcaseg_addon.blender import files, mesh_data

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if Path(path).suffix.lower() == ".off":
        return mesh_data.new_object(Path(path).stem, mesh_data.MeshArrays.of_faces(*read_mesh(path)))[0]
    [obj] = files.import_meshes(str(path))
    return obj
