"""Folder batch (worker processes, progress, resume, a failing mesh, CSV, contact sheet)
and the multi-view preview (only the decomposed object, framed on it)."""

import csv
import importlib.util
import os
import sys
import time

import numpy as np
import pytest

from conftest import bpy

from pcaseg_addon import parameters, report_schema
from shapes import cut_out, mannequin, write_obj


def write_off(path, vertices, faces):
    with open(path, "w") as fh:
        fh.write(f"OFF\n{len(vertices)} {len(faces)} 0\n")
        np.savetxt(fh, vertices, fmt="%.6f")
        np.savetxt(fh, np.c_[np.full(len(faces), len(faces[0])), faces], fmt="%d")


def creature_off(path, n_limbs, seed):
    from bench.creatures import make_creature

    c = make_creature(n_limbs, seed=seed, resolution=24)
    write_off(path, c.vertices, c.faces)
    return len(c.faces)


def _main(*argv):
    from pcaseg_addon.blender import batch

    return batch.main([str(a) for a in argv])


def _pixels(path):
    image = bpy.data.images.load(str(path))
    w, h = image.size
    px = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(px)
    bpy.data.images.remove(image)
    return px.reshape(h, w, 4)[::-1, :, :3]


@pytest.fixture
def folder(addon, tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    faces = {"three": creature_off(meshes / "three.off", 3, 1),
             "four": creature_off(meshes / "four.off", 4, 2)}
    (meshes / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0\n")
    (meshes / "notes.txt").write_text("not a mesh\n")
    return meshes, faces


def test_folder_run_resume_and_redo(folder, tmp_path, capfd):
    meshes, faces = folder
    out, sheet = tmp_path / "out", tmp_path / "sheet.png"
    code = _main("--input", meshes, "--out-dir", out, "--jobs", 2, "--contact-sheet", sheet,
                 "--iterations", 60)
    err = capfd.readouterr().err
    assert code == 1, err  # broken.off failed, the others did not stop
    assert "3 meshes in" in err and "0 already done, 3 to do with 2 workers" in err
    progress = [line for line in err.splitlines() if line.startswith("[")]
    assert [line.split("]")[0] for line in progress] == ["[1/3", "[2/3", "[3/3"]
    assert all("meshes/min" in line for line in progress) and "left)" in progress[0]
    assert "broken: failed: broken.off: " in err

    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert [r["mesh"] for r in rows] == ["broken.off", "four.off", "three.off"]
    assert list(rows[0]) == ["mesh", "faces", "parts", "seconds", "explained_pc1", "explained_pc2",
                             "explained_pc3", "error"]
    assert "file ends early" in rows[0]["error"] and rows[0]["faces"] == ""
    for row, name in zip(rows[1:], ("four", "three")):
        assert row["error"] == "" and int(row["faces"]) == faces[name]
        assert int(row["parts"]) == {"four": 4, "three": 3}[name]
        ev = [float(row[f"explained_pc{k}"]) for k in (1, 2, 3)]
        assert 1 >= ev[0] >= ev[1] >= ev[2] > 0 and float(row["seconds"]) > 0
        report = __import__("json").load(open(out / f"{name}.json"))
        assert report_schema.validate(report) == [] and report_schema.consistency(report) == []
        # The workers share the cores out (2 workers on 2 cores: one each).
        cores = report["overrides"].pop("cores")
        assert report["overrides"] == {"iterations": 60}
        assert cores == report["objects"][0]["parameters"]["cores"]
        assert cores == max(1, parameters.machine_cores() // 2)
        assert len(np.loadtxt(out / f"{name}.seg", dtype=int)) == faces[name]
        assert (out / f"{name}.png").is_file()
    assert not (out / "broken.json").exists()

    # The contact sheet: three tiles (two previews and a "failed" one), two columns.
    pixels = _pixels(sheet)
    assert pixels.shape[1] > 2 * 340 and pixels.shape[0] > 2 * 255  # 2 x 2 tiles
    assert len(np.unique(np.round(pixels, 1).reshape(-1, 3), axis=0)) > 10

    # Resume: nothing but the failed mesh is run again.
    stamp = os.path.getmtime(out / "three.json")
    time.sleep(0.05)
    code = _main("--input", meshes, "--out-dir", out, "--contact-sheet", sheet, "--iterations", 60)
    err = capfd.readouterr().err
    assert code == 1 and "2 already done, 1 to do" in err, err
    assert os.path.getmtime(out / "three.json") == stamp

    # A newer mesh, or other parameter options, are done again.
    future = time.time() + 5
    os.utime(meshes / "four.off", (future, future))
    (meshes / "broken.off").unlink()
    code = _main("--input", meshes, "--out-dir", out, "--iterations", 60, "--jobs", 1)
    err = capfd.readouterr().err
    assert code == 0 and "1 already done, 1 to do with 1 worker" in err, err
    assert [r["error"] for r in csv.DictReader(open(out / "summary.csv"))] == ["", ""]
    assert "0 already done, 2 to do" in _run_and_err(capfd, meshes, out, "--iterations", 50,
                                                     "--jobs", 1, "--csv", tmp_path / "s.csv")
    assert len(list(csv.DictReader(open(tmp_path / "s.csv")))) == 2
    assert not (out / ".pcaseg-work").exists()
    assert not [f for f in os.listdir(out) if f.endswith(".part")]
    assert "dask" not in sys.modules  # the local batch needs no Dask


@pytest.mark.skipif(importlib.util.find_spec("distributed") is not None,
                    reason="this Python has Dask (tests/cluster runs --scheduler)")
def test_scheduler_without_dask_says_how_to_install_it(addon, tmp_path, capsys):
    (tmp_path / "m").mkdir()
    creature_off(tmp_path / "m" / "a.off", 3, 1)
    assert _main("--input", tmp_path / "m", "--out-dir", tmp_path / "o", "--scheduler", "local") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--scheduler needs Dask's distributed package" in err[0], err
    assert "pip install dask distributed" in err[0] or "apt install python3-distributed" in err[0]
    assert not (tmp_path / "o").exists()


def _run_and_err(capfd, meshes, out, *extra):
    assert _main("--input", meshes, "--out-dir", out, *extra) == 0
    return capfd.readouterr().err


@pytest.mark.parametrize("argv, words", [
    ([], "needs --out-dir"),
    (["--out-dir", "{tmp}/o", "--json", "x.json"], "go to --out-dir"),
    (["--out-dir", "{tmp}/o", "--jobs", "0"], "--jobs must be at least 1"),
    (["--out-dir", "{tmp}/o", "--contact-sheet", "sheet.jpg"], "must end in .png"),
    (["--out-dir", "{tmp}/m/a.off/o"], "cannot create the folder"),
    (["--out-dir", "{tmp}/o", "--plots", "{tmp}/m/a.off/p"], "cannot create the folder"),
    (["--out-dir", "{tmp}/o", "--delta", "3"], "(delta, --delta) must be between 0 and 1"),
    (["--out-dir", "{tmp}/o", "--scheduler", "host:8786"], "give the scheduler's address"),
    (["--out-dir", "{tmp}/o", "--scheduler", "tcp://127.0.0.1:1", "--jobs", "2"],
     "--jobs is the number of workers of --scheduler local"),
])
def test_folder_option_errors_exit_2(addon, tmp_path, capsys, argv, words):
    (tmp_path / "m").mkdir()
    creature_off(tmp_path / "m" / "a.off", 3, 1)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert _main("--input", tmp_path / "m", *argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pcaseg: error: ") and words in err[0], err


def test_folder_outputs_go_to_new_folders_and_workers_get_a_clean_environment(
        addon, tmp_path, capfd, monkeypatch):
    """Every output folder is created (mkdir -p); a worker starts without this process's
    OCIO: a broken colour configuration here would show in the workers' logs (the
    failing mesh's log is kept) as an OpenColorIO error."""
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    write_off(meshes / "figure.off", *mannequin())  # small: the workers are what is tested
    (meshes / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0\n")
    bogus = tmp_path / "bogus.ocio"
    bogus.write_text("not: [an OCIO configuration\n")
    monkeypatch.setenv("OCIO", str(bogus))
    new = tmp_path / "new"
    out, plots = new / "a" / "out", new / "b" / "plots"
    sheet, summary = new / "c" / "sheet.png", new / "d" / "summary.csv"
    code = _main("--input", meshes, "--out-dir", out, "--plots", plots, "--contact-sheet", sheet,
                 "--csv", summary, "--iterations", 30, "--jobs", 2)
    err = capfd.readouterr().err
    assert code == 1 and "broken: failed" in err, err  # broken.off fails, as it should
    assert sheet.is_file() and summary.is_file() and (out / "figure.seg").is_file()
    assert sorted(p.name for p in plots.iterdir()) == ["figure_pca.png", "figure_protrusion.png"]
    log = (out / ".pcaseg-work" / "broken" / "log.txt").read_text()
    assert "file ends early" in log and "OpenColorIO" not in log, log


def test_folder_armature_reaches_the_workers(addon, tmp_path, capfd):
    """--armature goes to every worker: each mesh also gets <name>.blend holding the mesh
    with its results and PCASeg's armature; a mesh done before without it is redone."""
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    write_off(meshes / "figure.off", *mannequin())
    out = tmp_path / "out"
    assert _main("--input", meshes, "--out-dir", out, "--iterations", 30, "--jobs", 1) == 0
    assert not (out / "figure.blend").exists()
    assert _main("--input", meshes, "--out-dir", out, "--iterations", 30, "--jobs", 1,
                 "--armature") == 0
    assert "0 already done, 1 to do" in capfd.readouterr().err
    path = out / "figure.blend"
    assert path.is_file()
    with bpy.data.libraries.load(str(path)) as (src, dst):
        dst.objects = list(src.objects)
    arms = [o for o in dst.objects if o.type == "ARMATURE"]
    mesh = next(o for o in dst.objects if o.type == "MESH")
    assert len(arms) == 1 and len(arms[0].data.bones) == len(mesh.pcaseg.parts) > 1
    assert mesh.modifiers[mesh.pcaseg.rig_modifier].object == arms[0]


def test_empty_folder_and_folder_options_on_a_file(addon, tmp_path, capsys):
    assert _main("--input", tmp_path, "--out-dir", tmp_path / "o") == 2
    assert "no mesh files" in capsys.readouterr().err
    creature_off(tmp_path / "a.off", 3, 1)
    assert _main("--input", tmp_path / "a.off", "--jobs", 2) == 2
    assert "--jobs is for a folder" in capsys.readouterr().err


def test_same_stem_gets_the_extension(tmp_path):
    from pcaseg_addon.blender.batch_folder import mesh_files

    for name in ("horse.off", "horse.ply", "cat.obj", ".hidden.off", "read.me"):
        (tmp_path / name).write_text("")
    assert sorted(mesh_files(str(tmp_path))) == ["cat", "horse-off", "horse-ply"]


def test_preview_shows_only_the_object_from_four_views(addon, tmp_path):
    """Factory startup keeps the default cube on Blender 3.4; the preview must not show it
    (here the creature sits inside it), and each view frames the object."""
    from pcaseg_addon.blender import batch

    bpy.ops.wm.read_factory_settings(use_empty=False)
    if "Cube" not in bpy.data.objects:  # some builds start empty: make the cube ourselves
        bpy.ops.mesh.primitive_cube_add(size=2)
    cube = bpy.data.objects["Cube"]
    cube.scale = (3, 3, 3)
    path = tmp_path / "c.off"
    creature_off(path, 4, 2)
    png = tmp_path / "c.png"
    assert _main("--input", path, "--preview", png) == 0
    pixels = _pixels(png)
    assert pixels.shape == (600, 800, 3)
    assert not cube.hide_render and "~pcaseg-preview" not in bpy.data.objects
    background = batch_background()
    for r in range(2):
        for c in range(2):
            tile = pixels[r * 300 + 30:(r + 1) * 300 - 2, c * 400 + 2:(c + 1) * 400 - 2]
            ink = np.abs(tile - background).max(axis=2) > 0.05
            ys, xs = np.nonzero(ink)
            # framed: the object spans most of the tile one way or the other
            assert (xs.max() - xs.min()) > 0.7 * tile.shape[1] or \
                   (ys.max() - ys.min()) > 0.6 * tile.shape[0], (r, c)
            # the parts' colours show (not the cube's grey all over)
            hues = tile[ink].max(axis=1) - tile[ink].min(axis=1)
            assert (hues > 0.2).mean() > 0.1, (r, c)
    del batch


def batch_background():
    from pcaseg_addon.blender import preview

    return np.array(preview.BACKGROUND)


def _ink(tile):
    return np.abs(tile - batch_background()).max(axis=2) > 0.05


def _tiles(pixels):
    return [pixels[r * 300 + 30:(r + 1) * 300 - 2, c * 400 + 2:(c + 1) * 400 - 2]
            for r in range(2) for c in range(2)]


def test_preview_is_upright_for_z_up_y_up_and_flat_meshes(addon, tmp_path, capsys):
    """The same figure modelled Z up (OFF) and Y up (OBJ, as most OBJ files are) gives the
    same upright preview; a flat cut-out is seen face-on in all four tiles."""
    from pcaseg_addon import view_axes

    vertices, faces = mannequin()
    write_off(tmp_path / "z_up.off", vertices, faces)
    y_up = vertices[:, [0, 2, 1]] * [1, 1, -1]  # (x, y, z) Z up is (x, z, -y) Y up
    write_obj(tmp_path / "y_up.obj", y_up, faces)
    flat_v, flat_f = cut_out()
    write_obj(tmp_path / "flat.obj", flat_v, flat_f)
    assert view_axes.orientation(vertices)[0].tolist() == [0, 0, 1]
    assert view_axes.orientation(y_up)[0].tolist() == [0, 1, 0]
    assert view_axes.orientation(flat_v)[2]
    previews = {}
    for name in ("z_up.off", "y_up.obj", "flat.obj"):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        png = tmp_path / (name + ".png")
        assert _main("--input", tmp_path / name, "--preview", png, "--iterations", 10) == 0, \
            capsys.readouterr().err
        previews[name] = _pixels(png)
    # Z up and Y up: the same picture (the same silhouettes in every tile; the parts'
    # colours may differ, Blender's OBJ importer ordering the faces its own way)
    for a, b in zip(_tiles(previews["z_up.off"]), _tiles(previews["y_up.obj"])):
        assert (_ink(a) != _ink(b)).mean() < 0.01
    front, side, top, three_quarter = [_ink(t) for t in _tiles(previews["z_up.off"])]
    for ink in (front, side, three_quarter):  # standing: taller than wide
        ys, xs = np.nonzero(ink)
        assert ys.max() - ys.min() > 1.3 * (xs.max() - xs.min())
    ys, xs = np.nonzero(front)  # head up: the head is narrower than the two feet
    assert front[ys.min():ys.min() + 10].sum(axis=1).max() < 0.8 * front[ys.max() - 10:ys.max()].sum(axis=1).max()
    ys, xs = np.nonzero(top)  # from above: the shoulders' width, the feet's depth
    assert xs.max() - xs.min() > ys.max() - ys.min()
    # the cut-out: every tile shows it, upright, as wide as from the front
    flat_tiles = [_ink(t) for t in _tiles(previews["flat.obj"])]
    for ink in flat_tiles:
        ys, xs = np.nonzero(ink)
        assert ink.mean() > 0.1 and ys.max() - ys.min() > 1.3 * (xs.max() - xs.min())
