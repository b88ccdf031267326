"""Mesh files through Blender's own importers and exporters: --input and --export round trips."""

import json

import numpy as np
import pytest

from conftest import bpy, creature_object

IN_FORMATS = (".glb", ".fbx", ".usdc", ".obj", ".ply", ".stl")
OUT_FORMATS = (".glb", ".usdc", ".fbx", ".obj")


def _main(*argv):
    from pcaseg_addon.blender import batch

    return batch.main([str(a) for a in argv])


def _need(ext, table):
    from pcaseg_addon.blender import files

    if ext not in (files.readable() if table == "in" else files.writable()):
        pytest.skip(f"Blender {bpy.app.version_string} has no {ext} {'importer' if table == 'in' else 'exporter'}")


def _faces_per_material(path):
    """{material name: faces} of every mesh a file holds, read back with Blender's importer."""
    from pcaseg_addon.blender import files

    bpy.ops.wm.read_factory_settings(use_empty=True)
    counts = {}
    for obj in files.import_meshes(str(path)):
        index = np.empty(len(obj.data.polygons), np.int32)
        obj.data.polygons.foreach_get("material_index", index)
        for slot, n in zip(*np.unique(index, return_counts=True)):
            mat = obj.data.materials[slot] if slot < len(obj.data.materials) else None
            name = mat.name if mat else ""
            counts[name] = counts.get(name, 0) + int(n)
    return counts


def _creature_file(tmp_path, ext):
    """A creature written by Blender's own exporter as `ext`; returns (path, face count)."""
    from pcaseg_addon.blender import files

    obj = creature_object(n_limbs=4, seed=2)
    n_faces = len(obj.data.polygons)
    path = tmp_path / f"creature{ext}"
    files.export_scene(str(path))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return path, n_faces


@pytest.mark.parametrize("ext", IN_FORMATS)
def test_input_through_blenders_importer(addon, tmp_path, capsys, ext):
    _need(ext, "in")
    _need(ext, "out")
    path, n_faces = _creature_file(tmp_path, ext)
    report = tmp_path / "r.json"
    seg = tmp_path / "r.seg"
    assert _main("--input", path, "--json", report, "--seg", seg) == 0, capsys.readouterr().err
    [entry] = json.load(open(report))["objects"]
    assert entry["n_faces"] == n_faces and entry["n_parts"] >= 3, entry
    assert len(np.loadtxt(seg, dtype=int)) == n_faces


@pytest.mark.parametrize("ext", OUT_FORMATS)
def test_export_carries_one_material_per_leaf(addon, tmp_path, capsys, ext):
    _need(".glb", "in")
    _need(ext, "out")
    _need(ext, "in")
    path, n_faces = _creature_file(tmp_path, ".glb")
    report, out = tmp_path / "r.json", tmp_path / f"out{ext}"
    assert _main("--input", path, "--json", report, "--export", out) == 0, capsys.readouterr().err
    [entry] = json.load(open(report))["objects"]
    # The materials paint the leaves: each node's own faces (the body, its pieces, parts
    # and sub-parts), so a childless node's material holds all of its faces.
    tree = entry["tree"]
    plain = lambda name: name.replace("_", " ").replace(".", " ")  # as some formats spell it
    counts = {plain(name): n for name, n in _faces_per_material(out).items()}
    assert set(counts) <= {plain("PCASeg " + node["name"]) for node in tree}, (counts, tree)
    assert len(counts) >= entry["n_parts"] + 1 and sum(counts.values()) == n_faces, counts
    parents = {node["parent"] for node in tree}
    for node in tree:
        if node["node"] not in parents:
            assert counts[plain("PCASeg " + node["name"])] == node["n_faces"], (counts, node)


def test_formats_this_blender_cannot_read_or_write_are_named(addon, tmp_path, capsys):
    from pcaseg_addon.blender import files

    mesh = tmp_path / "mesh.xyz"
    mesh.write_text("0 0 0\n")
    assert _main("--input", mesh) == 2
    err = capsys.readouterr().err
    assert "cannot import '.xyz' files; it can import" in err and ".off" in err and ".obj" in err
    assert _main("--export", tmp_path / "out.xyz") == 2
    err = capsys.readouterr().err
    assert "cannot export '.xyz' files; it can export" in err and ", ".join(files.writable()) in err
    if ".usdc" not in files.readable():  # Debian's Blender 3.4 is built without USD
        (tmp_path / "a.usdc").write_bytes(b"")
        assert _main("--input", tmp_path / "a.usdc") == 2
        assert "cannot import '.usdc' files" in capsys.readouterr().err


def test_input_blend_opens_the_file(addon, tmp_path, capsys):
    creature_object(name="A")
    path = tmp_path / "a.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    report = tmp_path / "r.json"
    assert _main("--input", path, "--json", report, "--iterations", 10) == 0, capsys.readouterr().err
    data = json.load(open(report))
    assert [o["name"] for o in data["objects"]] == ["A"] and data["input"] == str(path)
