"""Install tests, offline, in real Blenders, each in a throw-away profile:

* the linux-x64 extension package into a temporary user extensions repository of the
  bpy module 5.0.1 and 4.2.23 LTS, in a Python without scipy, so that scipy can only
  come from the package's wheels (extension_session.py does the Blender side);
* the legacy add-on zip into Debian's Blender 3.4 (legacy_session.py), where scipy
  comes from the system python3 (python3-scipy).

Each: install, enable, decompose a generated creature, disable, remove, and nothing
of PCASeg or its wheels left behind.
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
TIMEOUT = 600


def _run(cmd, env, out, log):
    proc = subprocess.run([str(c) for c in cmd], env=env, capture_output=True, text=True, timeout=TIMEOUT,
                          cwd=str(env["TMPDIR"]))
    log.write_text(proc.stdout + "\n--- stderr ---\n" + proc.stderr)
    print(proc.stdout[-6000:])
    report = json.loads(out.read_text()) if out.exists() else None
    assert report is not None, ("the session wrote no report (exit %d); log %s:\n%s\n%s"
                                % (proc.returncode, log, proc.stdout[-3000:], proc.stderr[-3000:]))
    return proc, report


def _assert_ok(proc, report):
    assert not report["errors"], "\n".join(report["errors"] + ["steps:"] + report["steps"])
    assert proc.returncode == 0, proc.stderr[-3000:]


def _pcaseg_or_scipy(paths):
    return [p for p in paths if "pcaseg" in p.lower() or "scipy" in p.lower() or p.endswith(".whl")]


# bpy module -> the Python its Blender has, so the scipy wheel the package must give it
PYTHON_OF = {"5.3.1": "3.13", "5.0.1": "3.11", "4.5.17": "3.11", "4.2.23": "3.11"}


@pytest.mark.parametrize("bpy_version", ["5.3.1", "5.0.1", "4.5.17", "4.2.23"])
def test_extension_package_installs_uses_its_wheels_and_uninstalls_cleanly(
        bpy_version, packages, scipyless_python, isolated_env, tmp_path):
    python = scipyless_python(bpy_version)
    env, dirs = isolated_env(tmp_path)
    out = tmp_path / "report.json"
    repo_dir = tmp_path / "repo"
    proc, rep = _run([python, HERE / "extension_session.py", "--package", packages["linux-x64"],
                      "--repo-dir", repo_dir, "--out", out], env, out, tmp_path / "session.log")
    _assert_ok(proc, rep)

    assert rep["blender"].startswith(bpy_version)
    assert rep["scipy_before"] is None  # this Python had no scipy of its own
    assert not rep["online_access"]
    assert rep["install_result"] == ["FINISHED"] and rep["enabled"] and rep["operators_registered"]
    assert rep["module"].startswith("bl_ext.") and rep["module"].endswith(".pcaseg")

    # scipy: the package's wheel for this Python (cp311, or cp313 for 5.1+), unpacked into
    # the extensions' site-packages; numpy is the Blender's own (numpy 2 from 5.0 on)
    py = PYTHON_OF[bpy_version]
    tag = "cp" + py.replace(".", "")
    assert rep["python"].startswith(py + ".")
    site = rep["wheel_site_packages"]
    assert site.startswith(str(dirs["user"])) and site.endswith("python%s/site-packages" % py)
    assert rep["scipy_file"].startswith(os.path.realpath(site) + os.sep)
    assert rep["scipy_modules_elsewhere"] == []
    assert rep["scipy_version"] == "1.17.1"
    assert rep["scipy_wheel_tags"] and all(t.startswith("%s-%s-manylinux" % (tag, tag)) for t in rep["scipy_wheel_tags"])
    assert sorted(n for n in rep["wheel_site_contents"] if n.startswith("scipy")) == [
        "scipy", "scipy-1.17.1.dist-info", "scipy.libs"]  # one scipy: the other Python's wheel was left alone
    if bpy_version >= "5.3":
        assert rep["numpy_version"].startswith("2.")

    # the installed add-on did the work
    assert rep["decompose_result"] == ["FINISHED"]
    assert rep["operator_module"].startswith(rep["module"] + ".")
    assert rep["parts_found"] == rep["true_parts"] == 4

    # disable, uninstall, remove: nothing left
    assert rep["disabled"] and not rep["operators_after_disable"] and not rep["object_property_after_disable"]
    assert rep["wheel_site_after_disable"] == []  # Blender removes unused wheels on disable
    assert rep["uninstall_result"] == ["FINISHED"] and not rep["package_dir_after_uninstall"]
    assert rep["wheel_site_after_uninstall"] == []
    assert _pcaseg_or_scipy(rep["repo_after_uninstall"]) == []
    assert rep["repo_remove_result"] == ["FINISHED"] and not rep["repo_dir_after_remove"]
    assert rep["repo_module"] not in rep["repos_after"]
    left = rep["left_in_user_resources"]
    assert _pcaseg_or_scipy(left) == [], left
    left_files = [p for p in left if (dirs["user"] / p).is_file()]
    # Blender's own compatibility cache of enabled extensions is all that stays (empty dirs aside)
    assert left_files in ([], ["extensions/.cache/compat.dat"]), left_files
    # and the isolation held: nothing of Blender's went to the real profile via HOME
    assert not (dirs["home"] / ".config" / "blender").exists()
    assert _pcaseg_or_scipy([str(p) for p in dirs["home"].rglob("*")]) == []


@pytest.mark.blender_binary
def test_legacy_zip_installs_in_debian_blender_and_removes_cleanly(
        packages, blender_binary, isolated_env, tmp_path):
    env, dirs = isolated_env(tmp_path)
    version = subprocess.run([blender_binary, "--version"], capture_output=True, text=True,
                             env=env, timeout=120).stdout.split("\n")[0]
    parts = tuple(int(x) for x in version.split()[1].split(".")[:2]) if version.startswith("Blender ") else ()
    if not parts or parts >= (4, 2):
        pytest.skip("the legacy zip is for Blender 3.4 - 4.1; %s is %s" % (blender_binary, version))
    (dirs["user"] / "scripts" / "addons").mkdir(parents=True)
    out = tmp_path / "report.json"
    proc, rep = _run([blender_binary, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1",
                      "--python", HERE / "legacy_session.py", "--", "--package", packages["legacy"],
                      "--out", out], env, out, tmp_path / "session.log")
    _assert_ok(proc, rep)

    assert rep["blender"].startswith("%d.%d" % parts)
    assert rep["install_result"] == ["FINISHED"] and rep["installed_files"] > 10
    assert not rep["manifest_installed"]  # a legacy add-on: bl_info only
    assert rep["bl_info_version"] == packages["version"]
    assert rep["enabled"] and rep["operators_registered"]
    assert rep["module_file"].startswith(str(dirs["user"] / "scripts" / "addons" / "pcaseg"))
    # there is no wheel mechanism before 4.2: scipy is the Blender Python's own (python3-scipy)
    assert rep["scipy_file"] and not rep["scipy_file"].startswith(str(tmp_path)), rep["scipy_file"]
    assert rep["decompose_result"] == ["FINISHED"]
    assert rep["operator_module"].startswith("pcaseg.")
    assert rep["parts_found"] == rep["true_parts"] == 4
    assert rep["disabled"] and not rep["operators_after_disable"] and not rep["object_property_after_disable"]
    assert rep["remove_result"] == ["FINISHED"] and not rep["installed_after_remove"]
    assert rep["left_in_user_scripts"] == ["addons"], rep["left_in_user_scripts"]
    assert not (dirs["home"] / ".config" / "blender").exists()


def test_blender_c_pcaseg_is_a_command_of_the_installed_extension_in_blender_4(
        packages, blender4_binary, isolated_env, tmp_path):
    """A real Blender 4.x binary (Debian trixie's 4.3): install the package with Blender's
    own command line, then `blender -c pcaseg` does the batch, errors are one line."""
    import numpy as np

    from bench.creatures import make_creature

    env, dirs = isolated_env(tmp_path)

    def blender(*args):
        proc = subprocess.run([blender4_binary] + [str(a) for a in args], env=env, capture_output=True,
                              text=True, timeout=TIMEOUT, cwd=str(dirs["tmp"]))
        print(proc.stdout[-3000:], proc.stderr[-3000:])
        return proc

    installed = blender("--command", "extension", "install-file", "--repo", "user_default", "--enable",
                        packages["linux-x64"])
    assert installed.returncode == 0, installed.stdout + installed.stderr
    creature = make_creature(n_limbs=4, seed=3, resolution=40)
    mesh = tmp_path / "creature.off"
    with open(mesh, "w") as fh:
        fh.write("OFF\n%d %d 0\n" % (len(creature.vertices), len(creature.faces)))
        np.savetxt(fh, creature.vertices, fmt="%.6f")
        np.savetxt(fh, np.c_[np.full(len(creature.faces), 3), creature.faces], fmt="%d")
    out = tmp_path / "out" / "new"  # folders made as needed
    ran = blender("-c", "pcaseg", "--input", mesh, "--seg", out / "c.seg", "--json", out / "c.json",
                  "--preview", out / "c.png", "--output", out / "c.blend")
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "creature: body + 4 parts" in ran.stdout
    report = json.loads((out / "c.json").read_text())
    assert report["blender_version"].startswith("4.") and report["objects"][0]["n_parts"] == 4
    assert len((out / "c.seg").read_text().split()) == len(creature.faces)
    assert (out / "c.png").stat().st_size > 10_000 and (out / "c.blend").is_file()
    assert "Traceback" not in ran.stdout + ran.stderr
    bad = blender("-c", "pcaseg", "--input", tmp_path / "missing.off")
    assert bad.returncode == 2
    assert [line for line in bad.stderr.splitlines() if line.startswith("pcaseg: error:")], bad.stderr
    helped = blender("-c", "pcaseg", "--help")
    assert helped.returncode == 0 and "blender -c pcaseg" in helped.stdout


def test_without_its_wheels_the_package_fails_in_the_scipyless_python(
        packages, scipyless_python, isolated_env, tmp_path):
    """Control: the same package minus its wheels does not work there, so the test above
    shows the wheels at work (and not some scipy the test Python could reach)."""
    import zipfile

    stripped = tmp_path / packages["linux-x64"].name
    with zipfile.ZipFile(packages["linux-x64"]) as src, zipfile.ZipFile(stripped, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.filename.endswith(".whl"):
                continue
            data = src.read(item)
            if item.filename == "blender_manifest.toml":
                lines = data.decode().splitlines(keepends=True)
                out, skipping = [], False
                for line in lines:  # drop both `wheels = [...]` (multi-line top-level and generated)
                    if line.startswith("wheels = ["):
                        skipping = not line.rstrip().endswith("]")
                        continue
                    if skipping:
                        skipping = not line.startswith("]")
                        continue
                    out.append(line)
                data = "".join(out).encode()
            dst.writestr(item, data)
    python = scipyless_python("5.0.1")
    env, _dirs = isolated_env(tmp_path)
    out = tmp_path / "report.json"
    proc, rep = _run([python, HERE / "extension_session.py", "--package", stripped,
                      "--repo-dir", tmp_path / "repo", "--out", out], env, out, tmp_path / "session.log")
    assert rep["install_result"] == ["FINISHED"]  # Blender installs it ...
    assert rep["errors"] and proc.returncode != 0  # ... but PCASeg cannot work without scipy
    assert "scipy" in (proc.stdout + proc.stderr + " ".join(rep["errors"])).lower()
    assert not rep.get("scipy_file")


@pytest.mark.gui
@pytest.mark.blender_binary
def test_install_from_disk_in_the_gui_legacy_zip(packages, blender_binary, tmp_path):
    """The docs' screenshots: Preferences > Add-ons > Install... > the zip > Install Add-on,
    then the enabled entry (tools/screenshot_install.py; Debian's Blender under Xvfb)."""
    import shutil
    import struct

    from tools import screenshot_install

    if not shutil.which("xvfb-run"):
        pytest.skip("needs xvfb-run (apt-get install xvfb xauth)")
    version = subprocess.run([blender_binary, "--version"], capture_output=True, text=True,
                             timeout=120).stdout.split("\n")[0]
    if not version.startswith("Blender 3.") and not version.startswith(("Blender 4.0", "Blender 4.1")):
        pytest.skip("the legacy Install... flow is Blender 3.4 - 4.1's; %s is %s" % (blender_binary, version))
    status = screenshot_install.run(str(packages["legacy"]), str(tmp_path), blender_binary, timeout=180)
    assert status["ok"], "\n".join(status.get("errors", []) + status.get("steps", []) + [status.get("log", "")])
    assert "Traceback" not in status.get("log", "")
    for path in status["screenshots"].values():
        with open(path, "rb") as fh:
            head = fh.read(24)
        assert head[:8] == b"\x89PNG\r\n\x1a\n"
        assert struct.unpack(">II", head[16:24]) == screenshot_install.SIZE


@pytest.mark.gui
def test_install_from_disk_in_the_gui_of_blender_4_and_the_sidebar(packages, blender4_binary, isolated_env, tmp_path):
    """In a real Blender 4.x window (Debian trixie's 4.3 under Xvfb): Get Extensions >
    Install from Disk > the zip > Install from Disk, enabled on install; then the 3D
    Viewport's sidebar on the PCASeg tab, Decompose, a screenshot (tests/gui/gui_session.py).
    Output kept in $PCASEG_GUI_OUT (run_tests.sh: build/test-results/gui4)."""
    import shutil
    import struct

    if not shutil.which("xvfb-run"):
        pytest.skip("needs xvfb-run (apt-get install xvfb xauth)")
    out = Path(os.environ["PCASEG_GUI_OUT"]) if os.environ.get("PCASEG_GUI_OUT") else tmp_path / "gui4"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    env, dirs = isolated_env(tmp_path)
    downloads = dirs["home"] / "Downloads"  # the zip as a user has it
    downloads.mkdir()
    package = downloads / packages["linux-x64"].name
    shutil.copy2(packages["linux-x64"], package)
    session = HERE.parent / "gui" / "gui_session.py"
    width, height = 1600, 900
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 %dx%dx24" % (width, height), blender4_binary,
           "--factory-startup", "--enable-event-simulate", "-setaudio", "None",
           "--window-geometry", "0", "0", str(width), str(height), "--python-exit-code", "1",
           "--python", session, "--", "--out", out, "--install-from-disk", package,
           "--module", "bl_ext.user_default.pcaseg", "--timeout", str(TIMEOUT - 120)]
    proc = subprocess.run([str(c) for c in cmd], env=env, capture_output=True, text=True, timeout=TIMEOUT,
                          cwd=str(dirs["tmp"]))
    log = proc.stdout + "\n--- stderr ---\n" + proc.stderr
    (out / "blender.log").write_text(log)
    print(log[-6000:])
    status = json.loads((out / "status.json").read_text()) if (out / "status.json").exists() else None
    assert status is not None, "the GUI session wrote no status (exit %d); log %s" % (proc.returncode, out / "blender.log")
    assert not status["errors"], status["errors"] + status["steps"]
    assert proc.returncode == 0 and "Traceback" not in log
    assert status["blender"].startswith("4.")
    assert status["installed_from_disk"] and status["addon_enabled"] and "decompose" in status["operators"]
    assert status["tab_active"] and status["part_attribute"] and status["n_parts"] >= 1
    shots = [Path(p) for p in status["install_screenshots"]] + [Path(status["screenshot"])]
    assert [p.name for p in shots] == ["install_file_browser.png", "install_installed.png", "gui_screenshot.png"]
    for path in shots:
        with open(path, "rb") as fh:
            head = fh.read(24)
        assert head[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", head[16:24]) == (width, height)
        assert path.stat().st_size > 50_000, "%s: suspiciously small (blank window?)" % path
    # installed where Blender puts extensions: the throw-away profile, with the cp313 wheel's scipy
    site = dirs["user"] / "extensions" / ".local" / "lib" / "python3.13" / "site-packages"
    assert (dirs["user"] / "extensions" / "user_default" / "pcaseg" / "blender_manifest.toml").is_file()
    assert (site / "scipy").is_dir(), sorted(p.name for p in site.parent.rglob("*"))[:20]
