"""Mesh files in and out through Blender's own importers and exporters.

Each extension maps to the operators that read or write it, newest first (Blender 3.4's
Python add-ons, 4.0+'s built-in C++ ones); an add-on that provides one is enabled on
demand (the bpy module starts without them). Only .off, the benchmark's format, which
Blender cannot read, has a reader of its own (psb_io.read_off).
"""

import contextlib
import os

import bpy

# extension -> ((operator, add-on module or None, extra keyword arguments), ...)
IMPORTERS = {
    ".obj": (("wm.obj_import", None, {}), ("import_scene.obj", "io_scene_obj", {})),
    ".ply": (("wm.ply_import", None, {}), ("import_mesh.ply", "io_mesh_ply", {})),
    ".stl": (("wm.stl_import", None, {}), ("import_mesh.stl", "io_mesh_stl", {})),
    ".fbx": (("import_scene.fbx", "io_scene_fbx", {}),),
    ".glb": (("import_scene.gltf", "io_scene_gltf2", {}),),
    ".gltf": (("import_scene.gltf", "io_scene_gltf2", {}),),
    ".usd": (("wm.usd_import", None, {}),),
    ".usda": (("wm.usd_import", None, {}),),
    ".usdc": (("wm.usd_import", None, {}),),
    ".usdz": (("wm.usd_import", None, {}),),
    ".abc": (("wm.alembic_import", None, {}),),
    ".dae": (("wm.collada_import", None, {}),),
    ".x3d": (("import_scene.x3d", "io_scene_x3d", {}),),
    ".wrl": (("import_scene.x3d", "io_scene_x3d", {}),),
}
EXPORTERS = {
    ".glb": (("export_scene.gltf", "io_scene_gltf2", {"export_format": "GLB"}),),
    ".gltf": (("export_scene.gltf", "io_scene_gltf2", {"export_format": "GLTF_SEPARATE"}),),
    ".fbx": (("export_scene.fbx", "io_scene_fbx", {}),),
    ".usd": (("wm.usd_export", None, {}),),
    ".usda": (("wm.usd_export", None, {}),),
    ".usdc": (("wm.usd_export", None, {}),),
    ".usdz": (("wm.usd_export", None, {}),),
    ".obj": (("wm.obj_export", None, {}), ("export_scene.obj", "io_scene_obj", {})),
    ".ply": (("wm.ply_export", None, {}), ("export_mesh.ply", "io_mesh_ply", {})),
    ".stl": (("wm.stl_export", None, {}), ("export_mesh.stl", "io_mesh_stl", {})),
    ".abc": (("wm.alembic_export", None, {"face_sets": True}),),
    ".dae": (("wm.collada_export", None, {}),),
}
OWN_READERS = (".off", ".blend")  # psb_io.read_off; a .blend is opened


class FileError(Exception):
    """A file this Blender cannot read or write; the message names the formats it can."""


def _exists(idname):
    category, name = idname.split(".")
    op = getattr(getattr(bpy.ops, category), name)
    try:
        op.get_rna_type()
    except KeyError:
        return None
    return op


def _operator(table, ext):
    """(bpy.ops function, kwargs) for ext in this Blender, or None."""
    for idname, addon, kwargs in table.get(ext, ()):
        op = _exists(idname)
        if op is None and addon:
            import addon_utils

            if addon in {m.__name__ for m in addon_utils.modules()}:  # else not in this build
                addon_utils.enable(addon, default_set=False)
                op = _exists(idname)
        if op is not None:
            return op, kwargs
    return None


def readable():
    """The extensions --input takes in this Blender."""
    return sorted(OWN_READERS + tuple(ext for ext in IMPORTERS if _operator(IMPORTERS, ext)))


def writable():
    """The extensions --export takes in this Blender."""
    return sorted(ext for ext in EXPORTERS if _operator(EXPORTERS, ext))


def _extension(path):
    return os.path.splitext(path)[1].lower()


def check_readable(path):
    ext = _extension(path)
    if ext not in OWN_READERS and not _operator(IMPORTERS, ext):
        raise FileError(f"{os.path.basename(path)}: Blender {bpy.app.version_string} cannot import "
                        f"'{ext or 'no extension'}' files; it can import {', '.join(readable())}")


def check_writable(path):
    ext = _extension(path)
    if not _operator(EXPORTERS, ext):
        raise FileError(f"{os.path.basename(path)}: Blender {bpy.app.version_string} cannot export "
                        f"'{ext or 'no extension'}' files; it can export {', '.join(writable())}")


def _call(op, path, kwargs, what):
    """Run an importer or exporter; its failure becomes one FileError line."""
    try:
        with _numpy_bool_alias():
            op(filepath=os.path.abspath(path), **kwargs)
    except RuntimeError as exc:
        lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
        raise FileError(f"{os.path.basename(path)}: Blender's {_extension(path)} {what} failed"
                        + (f" ({lines[-1]})" if lines else "")) from None


@contextlib.contextmanager
def _numpy_bool_alias():
    """Blender 3.4's glTF add-on uses np.bool, which numpy 1.24 removed; Debian's Blender
    runs it with the system's newer numpy. The alias is there only during the call."""
    import numpy as np

    missing = "bool" not in np.__dict__ and bpy.app.version < (3, 6, 0)
    if missing:
        np.bool = np.bool_
    try:
        yield
    finally:
        if missing:
            del np.bool


def import_meshes(path):
    """Import a mesh file with Blender's importer (default axis conversion) into the scene;
    returns the new mesh objects."""
    check_readable(path)
    op, kwargs = _operator(IMPORTERS, _extension(path))
    before = set(bpy.data.objects)
    _call(op, path, kwargs, "importer")
    return [o for o in bpy.data.objects if o not in before and o.type == "MESH"]


def export_scene(path):
    """Write the scene with Blender's exporter for the file's extension."""
    check_writable(path)
    op, kwargs = _operator(EXPORTERS, _extension(path))
    _call(op, path, kwargs, "exporter")
