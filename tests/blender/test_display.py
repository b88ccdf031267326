"""The viewport display switch: Parts, Protrusion, First component, and back (issue 7)."""

import numpy as np
import pytest

from conftest import bpy, decorate, limbs_object, snapshot


def _shading():
    spaces = [a.spaces.active for a in bpy.context.screen.areas if a.type == "VIEW_3D"]
    if not spaces:
        pytest.skip("this Blender has no 3D viewport in its factory screen")
    return spaces[0].shading


def _corner_colours(mesh):
    values = np.empty(len(mesh.loops) * 4, np.float32)
    mesh.attributes["pcaseg_display"].data.foreach_get("color", values)
    return values.reshape(-1, 4)


@pytest.fixture
def shown(addon):
    obj = limbs_object()
    decorate(obj)
    shading = _shading()
    shading.type, shading.color_type = "SOLID", "MATERIAL"
    before = snapshot(obj)
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    return obj, before, shading


def test_parts_protrusion_and_first_component(shown):
    from pcaseg_addon import plots
    from pcaseg_addon.blender import display, mesh_data, results

    obj, _, shading = shown
    mesh = obj.data
    obj.pcaseg.display = "PARTS"
    attr = mesh.attributes["pcaseg_display"]
    assert (attr.domain, attr.data_type) == ("CORNER", "FLOAT_COLOR")
    assert mesh.color_attributes.active_color_name == "pcaseg_display"
    assert (shading.type, shading.color_type) == ("SOLID", "VERTEX")
    labels = np.empty(len(mesh.polygons), np.int32)
    mesh.attributes["pcaseg_part"].data.foreach_get("value", labels)
    expected = np.array([results.part_colour(k) for k in labels])[mesh_data.loop_faces(mesh)]
    parts = _corner_colours(mesh).copy()
    # The part colours, with a dark line along the borders: not what the materials show.
    inside = np.isclose(parts, expected, atol=1e-6).all(axis=1)
    border = np.isclose(parts[:, :3], expected[:, :3] * display.BORDER_DARKNESS, atol=1e-6).all(axis=1)
    assert (inside | border).all() and 0.02 < border.mean() < 0.5
    name, legend = display.shown()
    assert name == obj.name and [n for n, _ in legend["swatches"]] == [p.name for p in obj.pcaseg.parts]
    obj.pcaseg.parts[1].name = "Tail"
    assert display.shown()[1]["swatches"][1][0] == "Tail"

    obj.pcaseg.display = "PROTRUSION"
    protrusion = _corner_colours(mesh).copy()
    assert display.shown()[1]["title"] == "Protrusion"
    obj.pcaseg.display = "C1"
    c1 = _corner_colours(mesh)
    assert not np.allclose(parts, protrusion) and not np.allclose(protrusion, c1)
    assert np.isfinite(c1).all() and (c1 >= 0).all() and (c1 <= 1).all()
    # Two different ramps: protrusion sequential (low is dark), c1 diverging (0 is grey).
    values = results.face_values(mesh, "pcaseg_c1", np.float32)[mesh_data.loop_faces(mesh)]
    grey = plots.to_linear(plots.srgb_diverging([0.0]))[0]
    near_zero = np.abs(values) < 0.02 * np.abs(values).max()
    assert near_zero.any() and np.allclose(c1[near_zero, :3], grey, atol=0.03)
    ticks = [label for _, label in display.shown()[1]["ticks"]]
    assert ticks[0].endswith("min") and ticks[-1].endswith("max")
    assert mesh.attributes.active.name == "temperature"  # the attribute list is left alone


def test_deleting_the_shown_object_gives_the_shading_back(shown):
    from pcaseg_addon.blender import display

    obj, _, shading = shown
    obj.pcaseg.display = "PROTRUSION"
    assert shading.color_type == "VERTEX"
    bpy.data.objects.remove(obj)
    bpy.context.view_layer.update()  # as after any change: the depsgraph handler runs
    assert (shading.type, shading.color_type) == ("SOLID", "MATERIAL")
    assert display.shown() is None


def test_renaming_the_shown_object_keeps_it_shown(shown):
    from pcaseg_addon.blender import display

    obj, _, shading = shown
    obj.pcaseg.display = "C1"
    obj.name = "Renamed"
    bpy.context.view_layer.update()
    assert shading.color_type == "VERTEX" and display.shown()[0] == "Renamed"
    obj.pcaseg.display = "OFF"
    assert (shading.type, shading.color_type) == ("SOLID", "MATERIAL")


def test_a_script_removing_the_colours_gives_the_shading_back(shown):
    obj, _, shading = shown
    obj.pcaseg.display = "PARTS"
    obj.data.attributes.remove(obj.data.attributes["pcaseg_display"])
    bpy.context.view_layer.update()
    assert (shading.type, shading.color_type) == ("SOLID", "MATERIAL")


def test_off_restores_the_users_shading_and_colour_attribute(shown):
    obj, _, shading = shown
    obj.pcaseg.display = "PROTRUSION"
    obj.pcaseg.display = "OFF"
    assert (shading.type, shading.color_type) == ("SOLID", "MATERIAL")
    assert "pcaseg_display" not in obj.data.attributes
    assert obj.data.color_attributes.active_color_name == "Paint"


def test_clear_with_the_display_on_restores_everything(shown):
    obj, before, shading = shown
    obj.pcaseg.display = "C1"
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert obj.pcaseg.display == "OFF"
    assert (shading.type, shading.color_type) == ("SOLID", "MATERIAL")
    assert snapshot(obj) == before


def test_decompose_again_refreshes_the_display(shown):
    obj, _, _ = shown
    obj.pcaseg.display = "PARTS"
    first = _corner_colours(obj.data).copy()
    obj.pcaseg.lam = 1.0
    obj.pcaseg.iterations = 0
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert obj.pcaseg.display == "PARTS" and "pcaseg_display" in obj.data.attributes
    assert _corner_colours(obj.data).shape == first.shape


def test_ramp_is_monotonic_in_brightness():
    from pcaseg_addon.blender.display import ramp

    rgb = ramp(np.linspace(0, 1, 11))[:, :3]
    brightness = rgb @ [0.2126, 0.7152, 0.0722]
    assert np.all(np.diff(brightness) > 0)


def test_plots_are_packed_images_replaced_on_rerun_and_cleared(addon, tmp_path):
    obj = limbs_object()
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    pca, hist = obj.pcaseg.pca_image, obj.pcaseg.protrusion_image
    assert pca.name == "PCASeg PCA Limbs" and hist.name == "PCASeg Protrusion Limbs"
    assert pca.packed_file is not None and tuple(pca.size) == (1120, 500)
    pixels = np.empty(pca.size[0] * pca.size[1] * 4, np.float32)
    pca.pixels.foreach_get(pixels)
    rgb = pixels.reshape(-1, 4)[:, :3]
    from pcaseg_addon import plots

    for label in range(5):  # every part's colour is in the plot
        assert np.abs(rgb - plots.srgb_colour(label)).max(axis=1).min() < 0.02
    assert bpy.ops.pcaseg.show_plot(kind="protrusion") == {"FINISHED"}
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert sorted(i.name for i in bpy.data.images) == ["PCASeg PCA Limbs", "PCASeg Protrusion Limbs"]
    path = str(tmp_path / "plots.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Limbs"]
    assert obj.pcaseg.pca_image.has_data or obj.pcaseg.pca_image.packed_file is not None
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.pcaseg.clear() == {"FINISHED"}
    assert len(bpy.data.images) == 0


def test_no_plots_without_plots_output(addon):
    obj = limbs_object()
    obj.pcaseg.write_plots = False
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    assert obj.pcaseg.pca_image is None and not bpy.ops.pcaseg.show_plot.poll()


def test_a_saved_file_showing_a_result_gets_its_legend_back(shown, tmp_path):
    from pcaseg_addon.blender import display

    obj, _, _ = shown
    obj.pcaseg.display = "PROTRUSION"
    path = str(tmp_path / "shown.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert display.shown() is None
    bpy.ops.wm.open_mainfile(filepath=path)
    name, legend = display.shown()
    assert name == "Limbs" and legend["title"] == "Protrusion"
    bpy.data.objects["Limbs"].pcaseg.display = "OFF"
    assert display.shown() is None


def test_two_objects_shown_off_one_keeps_the_other(shown):
    from conftest import limbs_object
    from pcaseg_addon.blender import display

    obj, _, shading = shown
    other = limbs_object("Other")
    assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
    obj.pcaseg.display = "PROTRUSION"
    other.pcaseg.display = "C1"
    obj.pcaseg.display = "OFF"
    assert shading.color_type == "VERTEX" and display.shown()[0] == "Other"
    other.pcaseg.display = "OFF"
    assert (shading.type, shading.color_type) == ("SOLID", "MATERIAL")
