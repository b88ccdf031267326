"""Screenshots of installing the legacy add-on zip "from disk" in Blender 3.4 - 4.1, for the docs.

    python -m tools.screenshot_install                 # -> docs/images/install-legacy-*.png
    python -m tools.screenshot_install --out DIR --package dist/pcaseg-X.Y.Z-legacy.zip

Runs Debian's Blender with a real window under Xvfb, in a throw-away profile
(BLENDER_USER_*, HOME and TMPDIR in a temporary directory), with this file as its
--python script, which does from a timer what a user does:

1. Edit > Preferences > Add-ons (shown in the main window) > Install... : the file browser
   "Install Add-on" in the folder of the zip, the zip selected  ->  install-legacy-1-file-browser.png
2. Install Add-on: Blender installs it and filters the list down to it; the checkbox
   enables it, the entry expanded                                 ->  install-legacy-2-enabled.png

Blender 4.2+ (Get Extensions > Install from Disk) is shown by the install test in Debian
trixie's Blender 4.3 (tests/gui/gui_session.py --install-from-disk, run by
tests/install/test_install.py): docs/images/install-4x-*.png and panel-blender-4.3.png.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import traceback

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZE = (1280, 800)


# ------------------------------------------------------------------------------ outside Blender

def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m tools.screenshot_install", description=__doc__.split("\n\n")[0])
    ap.add_argument("--package", help="the legacy zip (default: dist/pcaseg-VERSION-legacy.zip, built if missing)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "images"))
    ap.add_argument("--blender", default=os.environ.get("PCASEG_BLENDER") or shutil.which("blender"))
    ap.add_argument("--timeout", type=float, default=180)
    args = ap.parse_args(argv)
    status = run(args.package, args.out, args.blender, args.timeout)
    for line in status.get("steps", []):
        print("  " + line)
    for err in status.get("errors", []):
        print("error: " + err, file=sys.stderr)
    return 0 if status.get("ok") else 1


def run(package, out, blender, timeout=180):
    """Make the screenshots in `out`; returns the session's status dict."""
    if package is None:
        sys.path.insert(0, ROOT)
        from tools import build_packages as bp

        version = bp.project_version()
        package = os.path.join(bp.DEFAULT_OUT, bp.package_names(version, ())["legacy"])
        if not os.path.exists(package):
            os.makedirs(bp.DEFAULT_OUT, exist_ok=True)
            bp.build_legacy(bp.DEFAULT_OUT, version)
    if not blender:
        return {"ok": False, "errors": ["no blender executable (apt-get install blender xvfb)"]}
    os.makedirs(out, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="pcaseg-shot-") as tmp:
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "BLENDER_"))}
        for name, sub in (("BLENDER_USER_RESOURCES", "user"), ("BLENDER_USER_CONFIG", "user/config"),
                          ("BLENDER_USER_SCRIPTS", "user/scripts"), ("HOME", "home"), ("TMPDIR", "tmp")):
            env[name] = os.path.join(tmp, sub)
            os.makedirs(env[name], exist_ok=True)
        os.makedirs(os.path.join(env["BLENDER_USER_SCRIPTS"], "addons"), exist_ok=True)
        # the zip as an artist has it: alone in their Downloads folder
        downloads = os.path.join(env["HOME"], "Downloads")
        os.makedirs(downloads)
        shutil.copy2(package, downloads)
        package = os.path.join(downloads, os.path.basename(package))
        status_file = os.path.join(tmp, "status.json")
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 %dx%dx24" % SIZE, blender, "--factory-startup",
               "--enable-event-simulate", "-noaudio", "--window-geometry", "0", "0", str(SIZE[0]), str(SIZE[1]),
               "--python-exit-code", "1", "--python", os.path.abspath(__file__), "--",
               "--package", os.path.abspath(package), "--out", os.path.abspath(out), "--status", status_file,
               "--timeout", str(timeout)]
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout + 60)
        if os.path.exists(status_file):
            with open(status_file) as fh:
                status = json.load(fh)
        else:
            status = {"ok": False, "errors": ["Blender wrote no status (exit %d): %s"
                                              % (proc.returncode, (proc.stdout + proc.stderr)[-2000:])]}
        status["log"] = proc.stdout[-4000:] + proc.stderr[-4000:]
        status["exit"] = proc.returncode
        if proc.returncode != 0:
            status["ok"] = False
    return status


# ------------------------------------------------------------------------------ inside Blender

def in_blender():
    import bpy

    argv = sys.argv[sys.argv.index("--") + 1:]
    opt = {argv[i].lstrip("-"): argv[i + 1] for i in range(0, len(argv) - 1, 2)}
    package, out, status_file = opt["package"], opt["out"], opt["status"]
    timeout = float(opt.get("timeout", 180))
    shots = {"file_browser": os.path.join(out, "install-legacy-1-file-browser.png"),
             "enabled": os.path.join(out, "install-legacy-2-enabled.png")}
    status = {"blender": bpy.app.version_string, "steps": [], "errors": [], "screenshots": {}, "ok": False}
    state = {"step": "wait_window", "t0": time.time(), "ticks": 0, "wait": 0}

    def note(msg):
        status["steps"].append("%5.1fs %s" % (time.time() - state["t0"], msg))
        print("screenshot_install:", msg, flush=True)

    def fail(msg):
        status["errors"].append(msg)
        note("FAILED: " + msg)
        state["step"] = "quit"

    def window():
        return bpy.context.window_manager.windows[0]

    def area_of(kind):
        areas = [a for a in window().screen.areas if a.type == kind]
        return max(areas, key=lambda a: a.width * a.height) if areas else None

    def override(area=None):
        kw = {"window": window(), "screen": window().screen}
        if area is not None:
            kw["area"] = area
            kw["region"] = next(r for r in area.regions if r.type == "WINDOW")
        return bpy.context.temp_override(**kw)

    def shoot(key):
        with override():
            bpy.ops.screen.screenshot(filepath=shots[key])
        if os.path.exists(shots[key]):
            status["screenshots"][key] = shots[key]
            note("screenshot %s" % shots[key])
        else:
            fail("no screenshot written to %s" % shots[key])

    def later(n):  # let Blender redraw for n ticks before the next step
        state["wait"] = n

    steps = {}

    def step(fn):
        steps[fn.__name__] = fn
        return fn

    @step
    def wait_window():
        if state["ticks"] >= 3 and area_of("VIEW_3D") is not None:
            win = window()
            x, y = win.width // 2, win.height // 2
            win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
            win.event_simulate(type="ESC", value="PRESS", x=x, y=y)  # close the splash screen
            win.event_simulate(type="ESC", value="RELEASE", x=x, y=y)
            note("window up, splash closed")
            state["step"] = "open_preferences"
            later(2)

    @step
    def open_preferences():
        prefs = bpy.context.preferences
        prefs.view.filebrowser_display_type = "SCREEN"  # the file browser fills the window, not a new one
        area = area_of("VIEW_3D")
        with override(area):
            bpy.ops.screen.screen_full_area()
        area = area_of("VIEW_3D")
        area.type = "PREFERENCES"
        prefs.active_section = "ADDONS"
        note("Preferences > Add-ons in the main window")
        state["step"] = "open_file_browser"
        later(3)

    @step
    def open_file_browser():
        area = area_of("PREFERENCES")
        with override(area):
            result = bpy.ops.preferences.addon_install("INVOKE_DEFAULT")
        note("Install... (preferences.addon_install): %s" % sorted(result))
        state["step"] = "choose_file"
        later(3)

    @step
    def choose_file():
        area = area_of("FILE_BROWSER")
        if area is None:
            fail("no file browser after Install...")
            return
        params = area.spaces.active.params
        params.directory = os.path.dirname(package).encode()
        params.filename = os.path.basename(package)
        params.display_type = "LIST_VERTICAL"
        with override(area):
            bpy.ops.file.refresh()
        state["step"] = "select_file"
        later(3)

    @step
    def select_file():
        area = area_of("FILE_BROWSER")
        params = area.spaces.active.params
        # click the zip, the only file in the folder (first row of the list), as a user would
        region = next(r for r in area.regions if r.type == "WINDOW")
        scale = bpy.context.preferences.system.ui_scale
        x, y = region.x + int(120 * scale), region.y + region.height - int(34 * scale)
        win = window()
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
        win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x, y=y)
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x + 600, y=y - 300)  # no hover highlight
        files = sorted(os.listdir(os.path.dirname(package)))
        note("file browser in %s (holds %s), clicked the first row" % (os.path.dirname(package), files))
        state["step"] = "check_selection"
        later(3)

    @step
    def check_selection():
        params = area_of("FILE_BROWSER").spaces.active.params
        if params.filename != os.path.basename(package):
            note("the click selected %r: setting the file name" % params.filename)
            params.filename = os.path.basename(package)
        state["step"] = "shot_file_browser"
        later(3)

    @step
    def shot_file_browser():
        shoot("file_browser")
        area = area_of("FILE_BROWSER")
        with override(area):
            result = bpy.ops.file.execute()  # the "Install Add-on" button
        note("Install Add-on: %s" % sorted(result))
        state["step"] = "enable"
        later(3)

    @step
    def enable():
        import addon_utils

        if area_of("PREFERENCES") is None:
            fail("the Preferences did not come back after the file browser")
            return
        mod = addon_utils.enable("pcaseg", default_set=True)
        if mod is None:
            fail("could not enable the installed add-on 'pcaseg'")
            return
        wm = bpy.context.window_manager
        wm.addon_search = "PCASeg"
        area = area_of("PREFERENCES")
        with override(area):
            bpy.ops.preferences.addon_expand(module="pcaseg")  # the triangle: show the details
        note("enabled %s from %s" % (mod.__name__, os.path.dirname(mod.__file__)))
        for a in window().screen.areas:
            a.tag_redraw()
        state["step"] = "shot_enabled"
        later(4)

    @step
    def shot_enabled():
        shoot("enabled")
        state["step"] = "quit"

    @step
    def quit():
        status["ok"] = not status["errors"] and len(status["screenshots"]) == 2
        with open(status_file, "w") as fh:
            json.dump(status, fh, indent=2)
        state["step"] = "done"
        with override():
            bpy.ops.wm.quit_blender()

    def tick():
        state["ticks"] += 1
        if state["step"] == "done":
            return None
        if state["wait"] > 0:
            state["wait"] -= 1
            return 0.3
        try:
            if time.time() - state["t0"] > timeout and state["step"] != "quit":
                fail("timed out in step %s" % state["step"])
            steps[state["step"]]()
        except Exception as ex:
            traceback.print_exc()
            status["errors"].append("%s in step %s: %s" % (type(ex).__name__, state["step"], ex))
            state["step"] = "quit"
        return 0.3

    bpy.app.timers.register(tick, first_interval=1.0, persistent=True)


if __name__ == "__main__":
    if "--status" in sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else False:
        in_blender()  # Blender's --python script (run() passes --status)
    else:
        sys.exit(main())
