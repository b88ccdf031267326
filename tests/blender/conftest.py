"""Fixtures for the Blender tests: a registered add-on and small meshes with known parts.

Every test starts from read_factory_settings(use_empty=True), so the tests run the same
under the bpy module and inside `blender -b`.
"""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs Blender's bpy module")


@pytest.fixture
def addon():
    """An empty factory scene with PCASeg registered; yields the pcaseg_addon package."""
    import pcaseg_addon
    from pcaseg_addon import blender_registration

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not blender_registration.is_registered():
        pcaseg_addon.register()
    yield pcaseg_addon


def link(mesh, name=None):
    """A new object for mesh in the scene, active and selected."""
    obj = bpy.data.objects.new(name or mesh.name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def link_bmesh(bm, name):
    """link() for a mesh made from bm (which is freed)."""
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    return link(mesh, name)


def creature_object(n_limbs=4, seed=1, resolution=16, name="Creature"):
    """A synthetic creature (about 3k triangles at resolution 16) as a Blender object."""
    from bench.creatures import make_creature

    c = make_creature(n_limbs, seed=seed, resolution=resolution)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(c.vertices.tolist(), [], c.faces.tolist())
    mesh.update()
    return link(mesh, name)


def limbs_object(name="Limbs"):
    """A quad mesh: a subdivided cube with four long extruded limbs, built with bmesh."""
    import bmesh
    from mathutils import Vector

    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=2.0)
    bmesh.ops.subdivide_edges(bm, edges=bm.edges[:], cuts=3, use_grid_fill=True)
    bm.faces.ensure_lookup_table()
    for axis, sign in ((0, 1), (0, -1), (1, 1), (2, 1)):
        normal = Vector([0.0, 0.0, 0.0])
        normal[axis] = sign
        # The face nearest the middle of that side of the cube.
        face = max(bm.faces, key=lambda f: f.normal.dot(normal) * 10 - (f.calc_center_median()
                                                                           - normal).length)
        region = [face]
        for step in range(6):
            out = bmesh.ops.extrude_face_region(bm, geom=region)
            verts = [e for e in out["geom"] if isinstance(e, bmesh.types.BMVert)]
            bmesh.ops.translate(bm, vec=normal * 0.5, verts=verts)
            # extrude_face_region keeps the faces it started from: remove them (inside now).
            bmesh.ops.delete(bm, geom=region, context="FACES_ONLY")
            region = [e for e in out["geom"] if isinstance(e, bmesh.types.BMFace)]
    return link_bmesh(bm, name)



@pytest.fixture
def limbs(addon):
    """limbs_object() after Decompose."""
    obj = limbs_object()
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    return obj


def face_values(mesh, name, dtype=np.int32):
    """The values of the face attribute `name` as an array of dtype."""
    values = np.empty(len(mesh.polygons), dtype)
    mesh.attributes[name].data.foreach_get("value", values)
    return values

def _values(attr):
    prop = {"FLOAT_VECTOR": "vector", "FLOAT2": "vector", "FLOAT_COLOR": "color",
            "BYTE_COLOR": "color"}.get(attr.data_type, "value")
    out = []
    for d in attr.data:
        v = getattr(d, prop)
        out.append(tuple(v) if hasattr(v, "__len__") and not isinstance(v, str) else v)
    return out


def snapshot(obj):
    """Everything of a mesh object that PCASeg must give back unchanged, as plain data."""
    mesh = obj.data
    snap = {}
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    snap["co"] = co.tobytes()
    for coll, prop in ((mesh.loops, "vertex_index"), (mesh.polygons, "loop_start"),
                       (mesh.polygons, "loop_total"), (mesh.polygons, "material_index"),
                       (mesh.edges, "vertices")):
        n = len(coll) * (2 if prop == "vertices" else 1)
        values = np.empty(n, np.int32)
        coll.foreach_get(prop, values)
        snap[prop] = values.tobytes()
    # repr: NaN equals NaN. Selection layers are skipped (bpy 5.0.1 misreports .select_edge's type).
    attrs = {a.name: (a.domain, a.data_type, repr(_values(a))) for a in mesh.attributes
             if not a.name.startswith(".select")}
    snap["attributes"] = attrs
    snap["uv"] = {uv.name: [tuple(d.uv) for d in uv.data] for uv in mesh.uv_layers}
    snap["materials"] = [m.name if m else None for m in mesh.materials]
    snap["slots"] = [(s.link, s.material.name if s.material else None) for s in obj.material_slots]
    snap["groups"] = [(g.name, g.index, g.lock_weight) for g in obj.vertex_groups]
    snap["weights"] = [sorted((g.group, round(g.weight, 7)) for g in v.groups) for v in mesh.vertices]
    snap["obj_props"] = {k: repr(obj[k]) for k in obj.keys() if k != "pcaseg"}
    snap["mesh_props"] = {k: repr(mesh[k]) for k in mesh.keys()}
    snap["active"] = (obj.vertex_groups.active_index, obj.active_material_index,
                      mesh.attributes.active.name if mesh.attributes.active else None,
                      mesh.color_attributes.active_color_name)
    snap["shape_keys"] = ([(k.name, [tuple(d.co) for d in k.data]) for k in mesh.shape_keys.key_blocks]
                          if mesh.shape_keys else None)
    if hasattr(obj, "face_maps"):
        snap["face_maps"] = [f.name for f in obj.face_maps]
        snap["face_map_layers"] = [[d.value for d in layer.data] for layer in mesh.face_maps]
    snap["all_materials"] = sorted(m.name for m in bpy.data.materials)
    return snap


def decorate(obj):
    """Give obj user data that PCASeg must keep: UVs, materials and indices, vertex
    groups with weights, attributes of every domain, custom properties, face sets."""
    mesh = obj.data
    n, m = len(mesh.vertices), len(mesh.polygons)
    mesh.uv_layers.new(name="UVMap")
    uv = np.random.default_rng(0).random(len(mesh.loops) * 2).astype(np.float32)
    mesh.uv_layers[0].data.foreach_set("uv", uv)
    for name, colour in (("Skin", (0.8, 0.6, 0.5, 1.0)), ("Eyes", (0.1, 0.1, 0.9, 1.0))):
        mat = bpy.data.materials.new(name)
        mat.diffuse_color = colour
        mesh.materials.append(mat)
    mesh.polygons.foreach_set("material_index", (np.arange(m) % 2).astype(np.int32))
    group = obj.vertex_groups.new(name="Body")  # the same name as PCASeg's body group
    group.add(list(range(0, n, 3)), 0.25, "REPLACE")
    obj.vertex_groups.new(name="Spine").add(list(range(1, n, 5)), 0.75, "REPLACE")
    obj.vertex_groups.active_index = 1
    a = mesh.attributes.new("temperature", "FLOAT", "POINT")
    a.data.foreach_set("value", np.linspace(0, 1, n).astype(np.float32))
    a = mesh.attributes.new("Body faces", "BOOLEAN", "FACE")  # PCASeg's body mask name
    a.data.foreach_set("value", (np.arange(m) % 3 == 0))
    a = mesh.attributes.new(".sculpt_face_set", "INT", "FACE")
    a.data.foreach_set("value", (np.arange(m) % 4 + 7).astype(np.int32))
    mesh.attributes.new("crease_custom", "FLOAT", "EDGE")
    paint = mesh.color_attributes.new("Paint", "BYTE_COLOR", "POINT")
    mesh.color_attributes.active_color = paint
    mesh.attributes.active = mesh.attributes["temperature"]
    obj["rig_id"] = "abc"
    mesh["lod"] = 2
    if hasattr(obj, "face_maps"):
        obj.face_maps.new(name="Head").add(list(range(0, m, 7)))
