"""The batch command: options, outputs, and one clear line with a non-zero exit on errors."""

import json
import os
import subprocess

import numpy as np
import pytest

from conftest import bpy, limbs_object
from pcaseg_addon.child_env import clean_environment

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BATCH = os.path.join(REPO, "pcaseg_addon", "batch.py")


def _write_off(path, obj, extra_faces=()):
    mesh = obj.data
    lines = ["OFF", f"{len(mesh.vertices)} {len(mesh.polygons) + len(extra_faces)} 0"]
    lines += ["%r %r %r" % tuple(v.co) for v in mesh.vertices]
    faces = [list(p.vertices) for p in mesh.polygons] + [list(f) for f in extra_faces]
    lines += [" ".join(map(str, [len(f)] + f)) for f in faces]
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return len(faces)


@pytest.fixture
def off_file(addon, tmp_path):
    obj = limbs_object()
    path = str(tmp_path / "limbs.off")
    n = _write_off(path, obj)
    bpy.data.objects.remove(obj)
    return path, n


@pytest.fixture
def blend_file(addon, tmp_path):
    limbs_object("A")
    limbs_object("B").location.x = 10
    path = str(tmp_path / "two.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return path


def _main(*argv):
    from pcaseg_addon.blender import batch

    return batch.main([str(a) for a in argv])


def _one_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pcaseg: error: "), err
    return err[0]


def test_help_documents_every_option(addon, capsys):
    assert _main("--help") == 0
    text = capsys.readouterr().out
    for option in ("--input", "--object", "--output", "--seg", "--json", "--preview", "--plots", "--delta",
                   "--iterations", "--lambda", "--blend", "blender -c pcaseg"):
        assert option in text, option


@pytest.mark.parametrize("argv, words", [
    (["--bogus"], "unrecognized arguments"),
    (["--delta", "abc"], "invalid float"),
    (["--input", "/no/such/mesh.off"], "does not exist"),
    (["--input", BATCH], "cannot import '.py' files; it can import"),
    (["--output", BATCH + "/cannot/be/a/folder/out.blend"], "cannot create the folder"),
    (["--preview", "out.jpg"], "must end in .png"),
    (["--json", "report.txt"], "must end in .json"),
    (["--plots", BATCH + "/plots"], "cannot create the folder"),
    (["--blend", "/no/such/file.blend"], "does not exist"),
    (["--delta", "7"], "Smoothing Step δ (delta, --delta) must be between 0 and 1, got 7.0"),
    (["--iterations", "-1"], "(iterations, --iterations) must be a whole number between 0 and 10000"),
])
def test_bad_options_and_paths_exit_2_with_one_line(addon, capsys, argv, words):
    assert _main(*argv) == 2
    assert words in _one_line(capsys)


def test_input_file_with_every_output(off_file, tmp_path, capsys):
    path, n_faces = off_file
    out = {k: str(tmp_path / f"out.{k}") for k in ("seg", "json", "png", "blend")}
    code = _main("--input", path, "--seg", out["seg"], "--json", out["json"],
                 "--preview", out["png"], "--output", out["blend"], "--plots", tmp_path,
                 "--delta", 0.4, "--iterations", 60, "--lambda", 0.25)
    assert code == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    assert "limbs: body + 4 parts" in printed
    labels = np.loadtxt(out["seg"], dtype=int)
    assert labels.shape == (n_faces,) and set(labels.tolist()) == set(range(5))
    report = json.load(open(out["json"]))
    assert report["pcaseg_version"] == "0.1.0" and report["blender_version"] == bpy.app.version_string
    [entry] = report["objects"]
    assert entry["n_faces"] == n_faces and entry["n_parts"] == 4
    assert (entry["parameters"]["delta"], entry["parameters"]["iterations"],
            entry["parameters"]["lam"]) == (0.4, 60, 0.25)
    assert [p["name"] for p in entry["parts"]] == ["Body", "Part 1", "Part 2", "Part 3", "Part 4"]
    assert len(entry["explained_variance_ratio"]) == 4 and set(entry["stage_seconds"]) >= {"smoothing"}
    image = bpy.data.images.load(out["png"])
    assert tuple(image.size) == (800, 600)
    pixels = np.empty(800 * 600 * 4, np.float32)
    image.pixels.foreach_get(pixels)
    colours = np.unique(np.round(pixels.reshape(-1, 4)[:, :3], 1), axis=0)
    assert len(colours) > 5  # the parts' colours, not a blank image
    for kind, size in (("pca", (1120, 500)), ("protrusion", (600, 360))):
        plot = bpy.data.images.load(str(tmp_path / f"limbs_{kind}.png"))
        assert tuple(plot.size) == size
    bpy.ops.wm.open_mainfile(filepath=out["blend"])
    obj = bpy.data.objects["limbs"]
    assert obj.pcaseg.has_result and len(obj.pcaseg.parts) == 5
    values = np.empty(len(obj.data.polygons), np.int32)
    obj.data.attributes["pcaseg_part"].data.foreach_get("value", values)
    np.testing.assert_array_equal(values, labels)
    assert "~pcaseg-preview" not in bpy.data.objects  # the preview camera is gone


def test_every_output_path_creates_its_folders(off_file, tmp_path, capsys):
    path, n_faces = off_file
    new = tmp_path / "new"
    out = {"--seg": new / "a" / "b" / "x.seg", "--json": new / "c" / "r.json",
           "--preview": new / "d" / "e" / "p.png", "--output": new / "f" / "o.blend",
           "--plots": new / "g" / "h"}
    argv = [str(a) for item in out.items() for a in item]
    assert _main("--input", path, "--iterations", 20, *argv) == 0, capsys.readouterr().err
    for option, made in out.items():
        assert made.is_dir() if option == "--plots" else made.is_file(), option
    assert sorted(p.name for p in out["--plots"].iterdir()) == ["limbs_pca.png", "limbs_protrusion.png"]


def test_blend_from_a_mesh_file_holds_that_mesh_alone(off_file, tmp_path, capsys):
    """Not the startup file's Cube, Camera and Light (blender -b starts with them)."""
    path, n_faces = off_file
    bpy.ops.wm.read_factory_settings(use_empty=False)
    if "Cube" not in bpy.data.objects:  # some builds start empty: make the startup scene ourselves
        bpy.ops.mesh.primitive_cube_add()
        bpy.ops.object.camera_add()
        bpy.ops.object.light_add()
    blend = tmp_path / "limbs.blend"
    assert _main("--input", path, "--iterations", 20, "--output", blend, "--armature") == 0, \
        capsys.readouterr().err
    assert "Cube" in bpy.data.objects  # this session's own scene is left as it was
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    assert [o.name for o in meshes] == ["limbs"]
    # what the run made, and only that: the mesh and its armature, in the file's scene
    assert sorted(o.type for o in bpy.context.scene.objects) == ["ARMATURE", "MESH"]
    assert len(bpy.data.objects) == 2 and not bpy.data.cameras and not bpy.data.lights
    assert list(bpy.data.meshes) == [meshes[0].data]
    obj = bpy.data.objects["limbs"]
    assert obj.pcaseg.has_result and len(obj.pcaseg.parts) == 5 and len(obj.data.polygons) == n_faces
    assert len(obj.data.materials) == 5


def test_child_blender_environment_is_clean(addon, monkeypatch):
    """What a Blender set for itself (the bpy module 5.3 sets OCIO with setenv: os.environ
    does not show it, but a child inherits it) and PYTHON* never reach a child."""
    def child_sees(env):
        out = subprocess.run(["env"], capture_output=True, text=True, env=env, timeout=60).stdout
        return {line.split("=", 1)[0] for line in out.splitlines() if "=" in line}

    if bpy.app.version >= (5, 3, 0) and "OCIO" not in os.environ:
        assert "OCIO" in child_sees(None)  # the leak that crashed Debian's Blender 3.4
    assert "OCIO" not in child_sees(clean_environment())
    monkeypatch.setenv("OCIO", "/somewhere/config.ocio")
    monkeypatch.setenv("PYTHONPATH", "/somewhere/else")
    monkeypatch.setenv("PYTHONHOME", "/somewhere/else")
    env = clean_environment()
    assert not {"OCIO", "PYTHONPATH", "PYTHONHOME"} & set(env) and env["PATH"] == os.environ["PATH"]
    assert not {"OCIO", "PYTHONPATH", "PYTHONHOME"} & child_sees(env)
    kept = clean_environment(keep_python=True, drop_prefixes=("PCASEG_",), EXTRA="1")
    assert kept["PYTHONPATH"] == "/somewhere/else" and "OCIO" not in kept and kept["EXTRA"] == "1"
    assert not [k for k in kept if k.startswith("PCASEG_")]


def test_seg_keeps_the_input_face_order_with_faces_blender_cannot_hold(addon, tmp_path, capsys):
    obj = limbs_object()
    path = str(tmp_path / "bad.off")
    n = _write_off(path, obj, extra_faces=[(0, 0, 1)])  # a face with a repeated vertex
    seg = str(tmp_path / "bad.seg")
    assert _main("--input", path, "--seg", seg) == 0, capsys.readouterr().err
    assert len(np.loadtxt(seg, dtype=int)) == n
    assert "left out" in capsys.readouterr().out
    assert len(bpy.data.objects["bad"].data.polygons) == n - 1


def test_objects_of_a_blend(blend_file, tmp_path, capsys):
    report = str(tmp_path / "r.json")
    assert _main("--blend", blend_file, "--json", report) == 0
    assert sorted(o["name"] for o in json.load(open(report))["objects"]) == ["A", "B"]
    seg = str(tmp_path / "a.seg")
    assert _main("--blend", blend_file, "--object", "B", "--seg", seg, "--iterations", 20) == 0
    assert len(np.loadtxt(seg, dtype=int)) == len(bpy.data.objects["B"].data.polygons)
    assert not bpy.data.objects["A"].pcaseg.has_result


def test_errors_during_the_run_exit_1_with_one_line(blend_file, tmp_path, capsys):
    capsys.readouterr()
    assert _main("--blend", blend_file, "--seg", str(tmp_path / "x.seg")) == 1
    assert "exactly one mesh" in _one_line(capsys)
    assert _main("--blend", blend_file, "--object", "Nope") == 1
    assert "no object named 'Nope' (meshes in this file: A, B)" in _one_line(capsys)
    garbage = tmp_path / "garbage.off"
    garbage.write_text("OFF\n3 1 0\n0 0 0\n1 0\n")
    assert _main("--input", garbage) == 1
    assert "garbage.off" in _one_line(capsys)
    assert _main("--input", garbage.parent / "missing.ply") == 2
    assert "missing.ply" in _one_line(capsys)


def test_empty_file_has_nothing_to_decompose(addon, capsys):
    assert _main() == 1
    assert "no mesh to decompose" in _one_line(capsys)


def test_cli_command_is_registered_on_blender_4_2_and_later(addon):
    from pcaseg_addon import blender_registration
    from pcaseg_addon.blender import batch

    if bpy.app.version >= (4, 2, 0):
        assert blender_registration._cli_handle is not None
    else:
        assert not hasattr(bpy.utils, "register_cli_command")
    assert batch.cli_command(["--iterations", "x"]) == 2


@pytest.mark.blender_binary
def test_blender_binary_runs_the_batch_script(blender_binary, off_file, tmp_path):
    path, n_faces = off_file
    seg = str(tmp_path / "b.seg")
    blend = str(tmp_path / "b.blend")
    base = [blender_binary, "-b", "--factory-startup", "-P", BATCH, "--"]
    # started as PCASeg starts its workers: none of this Blender's OCIO or Python settings
    env = clean_environment()
    ok = subprocess.run(base + ["--input", path, "--seg", seg, "--output", blend], capture_output=True,
                        text=True, timeout=300, env=env)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "OpenColorIO" not in ok.stdout + ok.stderr
    assert len(np.loadtxt(seg, dtype=int)) == n_faces
    # the command's own startup scene (Cube, Camera, Light) is not in the .blend it wrote
    bpy.ops.wm.open_mainfile(filepath=blend)
    assert [o.name for o in bpy.data.objects] == ["limbs"] and not bpy.data.cameras and not bpy.data.lights
    bad = subprocess.run(base + ["--input", "/no/such.off"], capture_output=True, text=True,
                         timeout=300, env=env)
    assert bad.returncode == 2
    assert [line for line in bad.stderr.splitlines() if line.startswith("pcaseg: error:")]
