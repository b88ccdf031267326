"""Select a part's faces, split parts into objects, and the background job behind the button."""

import numpy as np
import pytest

from conftest import bpy, face_values, limbs_object


def _labels(mesh):
    return face_values(mesh, "pcaseg_part")


def test_part_tools_need_a_result(addon):
    limbs_object()
    assert not bpy.ops.pcaseg.select_part.poll()
    assert not bpy.ops.pcaseg.split_parts.poll()


@pytest.mark.parametrize("start", ["OBJECT", "EDIT"])
def test_select_part_selects_exactly_its_faces(limbs, start):
    bpy.ops.object.mode_set(mode=start)
    assert bpy.ops.pcaseg.select_part(part=2) == {"FINISHED"}
    assert limbs.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    mesh = limbs.data
    selected = np.empty(len(mesh.polygons), bool)
    mesh.polygons.foreach_get("select", selected)
    np.testing.assert_array_equal(selected, _labels(mesh) == 2)
    bpy.ops.object.mode_set(mode="EDIT")
    assert bpy.ops.pcaseg.select_part(part=3, extend=True) == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    mesh.polygons.foreach_get("select", selected)
    np.testing.assert_array_equal(selected, np.isin(_labels(mesh), [2, 3]))


def _selection(mesh):
    """Selection and hide flags of every vertex, edge and face (Object Mode)."""
    out = []
    for coll in (mesh.vertices, mesh.edges, mesh.polygons):
        for prop in ("select", "hide"):
            values = np.empty(len(coll), bool)
            coll.foreach_get(prop, values)
            out.append(values.tobytes())
    return out


def _select_all_faces(obj, select):
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT" if select else "DESELECT")
    bpy.ops.object.mode_set(mode="OBJECT")


def _prepare_split(scenario):
    """A decorated, decomposed Limbs object in the state a user reaches before Split Parts."""
    from conftest import decorate

    obj = limbs_object()
    decorate(obj)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Bend")
    key.data[0].co = (5.0, 5.0, 5.0)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    if scenario == "object mode, every face selected":  # Tab, A, Tab
        _select_all_faces(obj, True)
    elif scenario == "other objects selected":
        other = limbs_object("Other")
        assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
        _select_all_faces(other, True)
        _select_all_faces(obj, True)
        other.select_set(True)
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.mode_set(mode="EDIT")  # both in Edit Mode, as Tab does
        assert other.mode == "EDIT"
        bpy.ops.object.mode_set(mode="OBJECT")
    elif scenario == "edit mode with a face selection":
        _select_all_faces(obj, False)
        mesh = obj.data
        faces = np.zeros(len(mesh.polygons), bool)
        faces[::3] = True
        from pcaseg_addon.operators.select_part import set_face_selection

        set_face_selection(mesh, faces)
        bpy.ops.object.mode_set(mode="EDIT")
    elif scenario == "after select part":
        assert bpy.ops.pcaseg.select_part(part=2) == {"FINISHED"}
        bpy.ops.object.mode_set(mode="OBJECT")  # Tab back
    elif scenario == "edit mode after select part, heat map shown":
        obj.pcaseg.display = "PROTRUSION"
        assert bpy.ops.pcaseg.select_part(part=1) == {"FINISHED"}
    return obj


SPLIT_SCENARIOS = ["object mode, every face selected", "other objects selected",
                   "edit mode with a face selection", "after select part",
                   "edit mode after select part, heat map shown"]


@pytest.mark.parametrize("scenario", SPLIT_SCENARIOS)
def test_split_parts_never_changes_the_original(addon, scenario):
    from conftest import snapshot

    obj = _prepare_split(scenario)
    mode = obj.mode
    others = {o.name: (o.mode, len(o.data.polygons)) for o in bpy.data.objects}
    bpy.ops.object.mode_set(mode="OBJECT")
    before, selection = snapshot(obj), _selection(obj.data)
    n_faces = len(obj.data.polygons)
    bpy.ops.object.mode_set(mode=mode)
    counts = [p.n_faces for p in obj.pcaseg.parts]
    names = [p.name for p in obj.pcaseg.parts]
    objects_before = set(bpy.data.objects)

    assert bpy.ops.pcaseg.split_parts() == {"FINISHED"}

    assert obj.mode == mode and bpy.context.view_layer.objects.active == obj
    pieces = set(bpy.data.objects) - objects_before
    for o in objects_before:
        assert (o.mode, len(o.data.polygons)) == others[o.name], o.name
    bpy.ops.object.mode_set(mode="OBJECT")
    assert snapshot(obj) == before and _selection(obj.data) == selection
    assert len(obj.data.polygons) == n_faces and obj.pcaseg.has_result
    assert sum(len(p.data.polygons) for p in pieces) == n_faces
    assert sorted(p.name for p in pieces) == sorted(f"Limbs {name}" for name in names)
    for label, (name, count) in enumerate(zip(names, counts)):
        piece = bpy.data.objects[f"Limbs {name}"]
        assert len(piece.data.polygons) == count and not piece.select_get()
        assert set(_labels(piece.data).tolist()) == {label}
        assert name in piece.vertex_groups and "UVMap" in piece.data.uv_layers
        assert "temperature" in piece.data.attributes and "pcaseg_display" not in piece.data.attributes
        assert [k.name for k in piece.data.shape_keys.key_blocks] == ["Basis", "Bend"]
        assert not piece.pcaseg.has_result and piece.pcaseg.display == "OFF"
        assert piece.mode == "OBJECT"
    if obj.data.shape_keys:  # the moved vertex went with the piece that holds vertex 0
        moved = [p for p in pieces
                 if any(tuple(d.co) == (5.0, 5.0, 5.0) for d in p.data.shape_keys.key_blocks[1].data)]
        assert len(moved) == 1


def test_split_parts_puts_loose_vertices_in_the_body_only(limbs):
    mesh = limbs.data
    n = len(mesh.vertices)
    mesh.vertices.add(1)
    assert bpy.ops.pcaseg.split_parts() == {"FINISHED"}
    body = bpy.data.objects["Limbs Body"]
    assert len(mesh.vertices) == n + 1
    loose = [o for o in bpy.data.objects if o.name.startswith("Limbs ")
             and len(o.data.vertices) > len({i for p in o.data.polygons for i in p.vertices})]
    assert loose == [body]


def test_job_runs_on_a_thread_and_reports_progress(limbs):
    from pcaseg_addon.blender import run

    job = run.Job([limbs]).start()
    job.wait()
    assert job.done and not job.errors and job.fraction == 1.0
    done = job.finish()
    assert [obj for obj, _, _ in done] == [limbs]


def test_cancelled_job_leaves_the_mesh_unchanged(addon):
    from conftest import snapshot
    from pcaseg_addon.blender import run

    obj = limbs_object()
    before = snapshot(obj)
    job = run.Job([obj])
    job.cancel()  # as if Esc came before the first progress report
    job.start().wait()
    assert job.cancelled and job.finish() == []
    assert snapshot(obj) == before and not obj.pcaseg.has_result


def test_job_reports_bad_meshes_without_raising(addon):
    from pcaseg_addon.blender import run

    mesh = bpy.data.meshes.new("NaN")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (float("inf"), 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("NaN", mesh)
    bpy.context.scene.collection.objects.link(obj)
    job = run.Job([obj]).start()
    job.wait()
    assert job.finish() == []
    assert job.errors and job.errors[0][0] == "NaN" and "infinite" in job.errors[0][1]


def test_panel_classes_are_registered(addon):
    for name in ("PCASEG_PT_main", "PCASEG_PT_advanced", "PCASEG_PT_results", "PCASEG_UL_parts"):
        cls = getattr(bpy.types, name)
        if hasattr(cls, "bl_category"):
            assert cls.bl_category == "PCASeg" and cls.bl_space_type == "VIEW_3D"
    for op in ("decompose", "clear", "select_part", "split_parts"):
        assert getattr(bpy.ops.pcaseg, op).get_rna_type().description
    assert bpy.ops.pcaseg.decompose.get_rna_type().name == "Decompose"


def test_settings_have_the_papers_defaults_and_tooltips(addon):
    obj = limbs_object()
    s = obj.pcaseg
    assert (s.delta, s.iterations) == (0.5, 100) and s.lam == pytest.approx(1 / 3)
    props = type(s).bl_rna.properties
    for name in ("delta", "iterations", "lam", "n_base", "persistence", "boundary_cleanup"):
        assert len(props[name].description) > 20, name


def test_invoke_without_an_event_loop_runs_to_the_end(addon):
    obj = limbs_object()
    assert bpy.ops.pcaseg.decompose("INVOKE_DEFAULT") == {"FINISHED"}
    assert obj.pcaseg.has_result


def test_base_patches_automatic_is_an_explicit_toggle(addon):
    s = limbs_object().pcaseg
    assert s.use_auto_base and s.parameters()["n_base"] is None
    s.use_auto_base, s.n_base = False, 64
    assert s.parameters()["n_base"] == 64
    assert type(s).bl_rna.properties["n_base"].hard_min == 1  # no magic 0


def test_decompose_and_clear_are_in_the_object_and_face_menus(addon):
    """The menus (and so F3 search, which searches menus) hold Decompose and Clear;
    tests/gui drives F3 in a window."""
    from pcaseg_addon.panels import menus

    for name in ("VIEW3D_MT_object", "VIEW3D_MT_edit_mesh_faces"):
        menu = getattr(bpy.types, name)
        assert menus.draw in menu._dyn_ui_initialize(), name
    menus.unregister()
    try:
        assert menus.draw not in bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
    finally:
        menus.register()
