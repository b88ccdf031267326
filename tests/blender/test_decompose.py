"""Decompose in real Blender: every output, its names, weights, modes and odd inputs."""

import numpy as np
import pytest

from conftest import bpy, creature_object, decorate, face_values, limbs_object, link, snapshot

PART = "pcaseg_part"


def _weights(obj):
    """(n_vertices, n_groups) weight matrix."""
    w = np.zeros((len(obj.data.vertices), len(obj.vertex_groups)))
    for v in obj.data.vertices:
        for g in v.groups:
            w[v.index, g.group] = g.weight
    return w


def test_labels_are_the_cores_labels_on_the_same_arrays(limbs):
    from pcaseg_addon.blender import mesh_data
    from pcaseg_addon.core import decompose

    arrays = mesh_data.read_object(limbs)
    expected = decompose(arrays.vertices, arrays.faces()).labels
    np.testing.assert_array_equal(face_values(limbs.data, PART), expected)


def test_limbs_are_found_and_every_output_is_named_after_its_part(limbs):
    state = limbs.pcaseg
    names = [p.name for p in state.parts]
    assert names == ["Body"] + [f"Part {i}" for i in range(1, len(names))]
    assert len(names) == 5  # the body and the four limbs
    mesh = limbs.data
    labels = face_values(mesh, PART)
    assert sorted(set(labels.tolist())) == list(range(5))
    for part in state.parts:
        assert part.n_faces == int((labels == part.label).sum())
        assert part.vertex_group == part.name and part.name in limbs.vertex_groups
        assert part.attribute == f"{part.name} faces"
        mask = mesh.attributes[part.attribute]
        assert (mask.domain, mask.data_type) == ("FACE", "BOOLEAN")
        np.testing.assert_array_equal(face_values(mesh, part.attribute, bool), labels == part.label)
        assert mesh.materials[part.label].name == f"PCASeg {part.name}"
    assert sum(p.area_fraction for p in state.parts) == pytest.approx(1.0)
    np.testing.assert_array_equal(face_values(mesh, ".sculpt_face_set"), labels + 1)
    index = np.empty(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("material_index", index)
    np.testing.assert_array_equal(index, labels)
    if bpy.app.version < (4, 0, 0):
        assert [f.name for f in limbs.face_maps] == names
        values = np.array([d.value for d in mesh.face_maps[0].data])
        np.testing.assert_array_equal(values, labels)


def test_materials_have_distinct_readable_colours(limbs):
    colours = np.array([m.diffuse_color[:3] for m in limbs.data.materials])
    distance = np.linalg.norm(colours[:, None] - colours[None], axis=-1)
    assert distance[~np.eye(len(colours), dtype=bool)].min() > 0.1
    for part, mat in zip(limbs.pcaseg.parts, limbs.data.materials):
        assert tuple(part.colour) == pytest.approx(tuple(mat.diffuse_color))


def test_float_attributes_protrusion_and_first_component(limbs):
    mesh = limbs.data
    for name in ("pcaseg_protrusion", "pcaseg_c1"):
        attr = mesh.attributes[name]
        assert (attr.domain, attr.data_type) == ("FACE", "FLOAT")
    p = face_values(mesh, "pcaseg_protrusion", np.float32)
    c1 = face_values(mesh, "pcaseg_c1", np.float32)
    assert np.isfinite(p).all() and np.isfinite(c1).all()
    assert p.min() >= 0.0 and p.max() <= 1.0 and p.max() > 0.5
    labels = face_values(mesh, PART)
    assert c1[labels > 0].mean() > c1[labels == 0].mean()  # the parts stick out along PC1


def test_vertex_weights_sum_to_one_and_blend_at_borders(limbs):
    w = _weights(limbs)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-6)
    assert ((w > 0) & (w < 1)).any(axis=1).sum() > 0  # border vertices blend
    # A vertex's weight in a part is its share of surrounding face area in that part.
    from pcaseg_addon.blender import mesh_data

    arrays = mesh_data.read_object(limbs)
    labels = face_values(limbs.data, PART)
    area = np.array([p.area for p in limbs.data.polygons])
    v = int(np.flatnonzero(((w > 0) & (w < 1)).any(axis=1))[0])
    around = np.unique(arrays.corner_face[arrays.corner_vertex == v])
    for part in limbs.pcaseg.parts:
        share = area[around][labels[around] == part.label].sum() / area[around].sum()
        assert w[v, limbs.vertex_groups[part.vertex_group].index] == pytest.approx(share, abs=1e-5)


def test_explained_variance_and_report(limbs):
    ev = list(limbs.pcaseg.explained_variance)
    assert ev == sorted(ev, reverse=True) and sum(ev) == pytest.approx(1.0, abs=1e-4)
    assert limbs.pcaseg.has_result


def test_renaming_a_part_propagates(limbs):
    part = limbs.pcaseg.parts[1]
    old = part.name
    part.name = "Left Arm"
    assert "Left Arm" in limbs.vertex_groups and old not in limbs.vertex_groups
    assert "Left Arm faces" in limbs.data.attributes and f"{old} faces" not in limbs.data.attributes
    assert limbs.data.materials[1].name == "PCASeg Left Arm"
    assert f"PCASeg {old}" not in bpy.data.materials  # no orphan left behind
    if bpy.app.version < (4, 0, 0):
        assert "Left Arm" in limbs.face_maps
    part.name = ""  # refused: a part needs a name
    assert part.name == "Left Arm"
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert "Left Arm" not in limbs.vertex_groups and "PCASeg Left Arm" not in bpy.data.materials


def test_rerun_replaces_previous_results(limbs):
    first = snapshot(limbs)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    again = snapshot(limbs)
    assert again == first
    assert not [m.name for m in bpy.data.materials if "." in m.name]
    assert not [g.name for g in limbs.vertex_groups if "." in g.name]


def test_user_data_with_pcaseg_names_is_not_touched(addon):
    obj = limbs_object()
    decorate(obj)  # has a "Body" vertex group and a "Body faces" attribute of its own
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    body = obj.pcaseg.parts[0]
    assert body.vertex_group == "Body.001" and body.attribute == "Body faces.001"
    assert obj.vertex_groups.active_index == 1  # the user's active group stays active
    assert obj.data.attributes.active.name == "temperature"
    assert obj.data.materials[0].name == "Skin" and len(obj.data.materials) == 2 + 5


def test_edit_mode_is_kept_and_unsaved_edits_are_decomposed(addon):
    import bmesh

    obj = limbs_object()
    bpy.ops.object.mode_set(mode="EDIT")
    bm = bmesh.from_edit_mesh(obj.data)
    bmesh.ops.triangulate(bm, faces=bm.faces[:12])
    bmesh.update_edit_mesh(obj.data)
    n_faces = len(bm.faces)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert obj.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    assert len(obj.data.polygons) == n_faces
    assert len(face_values(obj.data, PART)) == n_faces
    assert len(obj.pcaseg.parts) == 5


def test_edit_mode_results_equal_object_mode_results(addon):
    # B is a copy of A's mesh: built twice, bmesh may order the faces differently (3.4).
    a = limbs_object("A")
    b_mesh = a.data.copy()
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    a.select_set(False)
    b = link(b_mesh, "B")
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    np.testing.assert_array_equal(face_values(a.data, PART), face_values(b.data, PART))
    np.testing.assert_allclose(_weights(a), _weights(b))


def test_creature(addon):
    obj = creature_object(n_limbs=4, seed=1)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert 2 <= len(obj.pcaseg.parts) - 1 <= 6


def test_script_function_with_overrides(addon):
    from pcaseg_addon.blender import clear_object, decompose_object

    obj = limbs_object()
    result = decompose_object(obj, iterations=10, lam=0.5, outputs={"vertex_groups"})
    assert result.parameters["iterations"] == 10 and result.parameters["lam"] == 0.5
    assert obj.pcaseg.iterations == 100  # the saved settings are not changed
    assert len(obj.vertex_groups) == result.n_parts + 1
    assert len(obj.data.materials) == 0 and ".sculpt_face_set" not in obj.data.attributes
    assert clear_object(obj) and not clear_object(obj)


# --- what the operator refuses, and odd input (issue 5) -----------------------------------

def _reason():
    from pcaseg_addon.blender import run

    return run.why_not_decomposable(bpy.context.active_object)


def test_poll_says_why_for_no_object_and_non_meshes(addon):
    assert not bpy.ops.pcaseg.decompose.poll()
    assert "Select a mesh" in _reason()
    empty = bpy.data.objects.new("Empty", None)
    bpy.context.scene.collection.objects.link(empty)
    bpy.context.view_layer.objects.active = empty
    assert not bpy.ops.pcaseg.decompose.poll()
    assert "not a mesh" in _reason()
    curve = bpy.data.objects.new("Curve", bpy.data.curves.new("Curve", "CURVE"))
    bpy.context.scene.collection.objects.link(curve)
    bpy.context.view_layer.objects.active = curve
    assert "Curve is not a mesh (curve)" == _reason()
    with pytest.raises(RuntimeError):
        bpy.ops.pcaseg.decompose()


def test_empty_mesh_and_loose_geometry_get_a_message(addon):
    empty = link(bpy.data.meshes.new("Nothing"))
    assert not bpy.ops.pcaseg.decompose.poll() and "no faces" in _reason()
    mesh = bpy.data.meshes.new("Loose")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1)], [])
    empty.select_set(False)
    link(mesh)
    assert "no faces" in _reason()


def test_several_selected_objects_are_each_decomposed(addon):
    a, b = limbs_object("A"), limbs_object("B")
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    bpy.context.scene.collection.objects.link(lamp)
    for obj in (a, b, lamp):
        obj.select_set(True)
    bpy.context.view_layer.objects.active = b
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert a.pcaseg.has_result and b.pcaseg.has_result
    assert "pcaseg" not in lamp.keys() or not lamp.pcaseg.has_result


def test_bad_mesh_reports_an_error_not_a_traceback(addon):
    mesh = bpy.data.meshes.new("NaN")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0), (float("nan"), 0, 1)], [], [(0, 1, 2), (0, 2, 3)])
    obj = link(mesh)
    before = snapshot(obj)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.pcaseg.decompose()
    assert "NaN" in str(err.value) and "Traceback" not in str(err.value)
    assert snapshot(obj) == before and not obj.pcaseg.has_result


def test_flat_and_symmetric_meshes(addon):
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere = bpy.context.active_object
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert len(sphere.pcaseg.parts) == 1 and "body" in sphere.pcaseg.report.lower()
    # Not by luck: on one CPU's rounding this sphere once came out with a cap.
    assert "convex" in sphere.pcaseg.report
    sphere.select_set(False)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}


def test_shape_keys_and_modifiers_decompose_the_base_mesh_and_say_so(addon):
    obj = limbs_object()
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Squash")
    co = np.empty(len(obj.data.vertices) * 3, np.float32)
    key.data.foreach_get("co", co)
    key.data.foreach_set("co", co * np.tile([1.0, 1.0, 0.2], len(co) // 3).astype(np.float32))
    key.value = 1.0
    obj.modifiers.new("Subdivision", "SUBSURF")
    before = snapshot(obj)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    report = obj.pcaseg.report
    assert "shape keys" in report and "modifier" in report
    assert len(face_values(obj.data, PART)) == len(obj.data.polygons)
    assert len(obj.pcaseg.parts) == 5
    assert snapshot(obj)["shape_keys"] == before["shape_keys"]


def test_library_linked_and_override_data_are_refused(addon, tmp_path):
    obj = limbs_object("Linked")
    path = str(tmp_path / "library.blend")
    bpy.data.libraries.write(path, {obj})
    bpy.data.objects.remove(obj)
    with bpy.data.libraries.load(path, link=True) as (source, target):
        target.objects = ["Linked"]
    linked = target.objects[0]
    bpy.context.scene.collection.objects.link(linked)
    bpy.context.view_layer.objects.active = linked
    assert not bpy.ops.pcaseg.decompose.poll()
    assert "linked from the library" in _reason()
    override = linked.override_create(remap_local_usages=True)
    bpy.context.view_layer.objects.active = override
    assert not bpy.ops.pcaseg.decompose.poll()
    assert "linked" in _reason() or "override" in _reason()


def test_loose_vertices_and_edges_beside_faces_are_ignored_and_reported(addon):
    obj = limbs_object()
    mesh = obj.data
    n = len(mesh.vertices)
    mesh.vertices.add(3)
    for i, co in enumerate([(9, 9, 9), (9, 9, 10), (9, 10, 10)]):
        mesh.vertices[n + i].co = co
    mesh.edges.add(1)
    mesh.edges[-1].vertices = (n + 1, n + 2)
    mesh.update()
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert "loose" in obj.pcaseg.report
    w = _weights(obj)
    np.testing.assert_allclose(w[:n].sum(axis=1), 1.0, atol=1e-6)
    assert not w[n:].any()  # a vertex on no face belongs to no part
    assert len(obj.pcaseg.parts) == 5


def test_linked_duplicates_are_decomposed_once(addon):
    a = limbs_object("A")
    b = bpy.data.objects.new("B", a.data)
    bpy.context.scene.collection.objects.link(b)
    b.select_set(True)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert a.pcaseg.has_result and not b.pcaseg.has_result
    assert len(a.data.materials) == 5


def test_rename_in_edit_mode(limbs):
    bpy.ops.object.mode_set(mode="EDIT")
    limbs.pcaseg.parts[0].name = "Torso"
    bpy.ops.object.mode_set(mode="OBJECT")
    assert "Torso" in limbs.vertex_groups and "Torso faces" in limbs.data.attributes
    assert limbs.data.materials[0].name == "PCASeg Torso"


def test_unwelded_triangle_soup_is_decomposed_like_the_welded_mesh(addon):
    import bmesh

    welded = limbs_object("Welded")
    soup_mesh = welded.data.copy()  # the same faces in the same order, see above
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    welded.select_set(False)
    soup = link(soup_mesh, "Soup")
    bm = bmesh.new()
    bm.from_mesh(soup.data)
    bmesh.ops.split_edges(bm, edges=bm.edges[:])  # every face gets its own vertices
    bm.to_mesh(soup.data)
    bm.free()
    assert len(soup.data.vertices) == len(soup.data.loops)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    np.testing.assert_array_equal(face_values(soup.data, PART), face_values(welded.data, PART))
    w = _weights(soup)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-6)
    assert set(np.unique(w).tolist()) <= {0.0, 1.0}  # a soup vertex lies on one face only


def creature_on_workers(monkeypatch):
    """A small creature that takes the paths a big mesh takes: the patch graph and its
    workers (skips where there is no fork)."""
    from pcaseg_addon.core import cores, protrusion

    if not cores.can_fork():
        pytest.skip("worker processes need fork (Linux)")
    monkeypatch.setattr(protrusion, "FINE_MAX_FACES", 1000)
    monkeypatch.setattr(protrusion, "PATCH_CELLS", 300)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    return creature_object(n_limbs=4, seed=1)


def test_two_cores_in_the_operators_thread_give_the_one_core_labels(addon, monkeypatch):
    """Worker processes forked from this Blender (its Python, whatever sys.executable is),
    from the thread the modal operator runs the core on: the same labels as one core."""
    from pcaseg_addon.blender import run

    obj = creature_on_workers(monkeypatch)
    one = run.decompose_object(obj, cores=1)
    job = run.Job([obj], dict(cores=2)).start()
    job.wait()
    assert not job.errors
    [(_, two, _)] = job.finish()
    assert two.parameters["cores"] == 2
    np.testing.assert_array_equal(two.labels, one.labels)
    np.testing.assert_array_equal(two.protrusion, one.protrusion)
    np.testing.assert_array_equal(face_values(obj.data, PART), one.labels)


def test_no_worker_process_is_left_after_a_two_core_decompose(addon, monkeypatch):
    """Every worker forked from this Blender (from the operator's thread) is collected
    before the job ends, also those whose results the clean-up gives up (every part spoilt
    by an earlier one and its worker still busy, forced here): a worker left to itself
    outlived Blender 4.3."""
    import multiprocessing
    import time

    from processes import children

    from pcaseg_addon.blender import run
    from pcaseg_addon.core import boundary

    obj = creature_on_workers(monkeypatch)
    before = set(children())
    alone = boundary._clean_alone

    def slow(args):
        time.sleep(60)  # in the worker: the job does not wait for it
        return alone(args)

    for forced in (False, True):
        if forced:
            monkeypatch.setattr(boundary, "_clean_alone", slow)
            monkeypatch.setattr(boundary, "_spoilt", lambda *args, **kwargs: True)
        job = run.Job([obj], dict(cores=2, depth=2)).start()
        job.wait()
        assert not job.errors
        job.finish()
        assert multiprocessing.active_children() == []
        assert set(children()) <= before
