"""Startup script for the GUI test (tests/gui/test_gui_screenshot.py).

Run by Blender with a real window (Debian's blender under Xvfb):

    blender --factory-startup --enable-event-simulate -setaudio None \
        --python tests/gui/gui_session.py -- --out DIR [--module pcaseg_addon]

Driven by a timer once the window is up, it does what a user would do:
with --install-from-disk ZIP (Blender 4.2+), first Edit > Preferences > Get
Extensions > Install from Disk: the file browser on the zip (a screenshot,
install_file_browser.png), its Install from Disk button, the installed entry
(install_installed.png), back to the 3D Viewport; then
enable the add-on (installed in $BLENDER_USER_SCRIPTS/addons by the test, or the
extension just installed: --module bl_ext.user_default.pcaseg),
add a creature mesh, open the 3D Viewport sidebar (N) at its default width, switch it
to the PCASeg tab (the mouse wheel over the sidebar's tabs, simulated events, until a
PCASeg panel is drawn), run Decompose by F3 search (F3, type "decompose", Enter: it is
only found if a menu holds it), wait for its results, take a screenshot of the window
and crops of the panel and of the viewport with each Show choice and its legend, save
the PCA plot, use each hand edit as its button does (Merge Parts, Split Part Here at the
3D cursor, Move Cut dragged with the mouse, Assign to Part in Edit Mode, Re-decompose
Part through its dialog; a screenshot after each: edit-*.png), then Tab into Edit Mode
and F3 "clear decomposition" (the Face menu),
write DIR/status.json and quit.

Any Python error is printed with its traceback (the test fails on it) and
recorded in status.json; a watchdog quits after --timeout seconds.
"""

import faulthandler
import json
import os
import shutil
import subprocess
import sys
import time
import traceback

import bpy

# On a crash, Python's stack of every thread (the Job's worker too) beside Blender's own.
faulthandler.enable(all_threads=True)

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def _arg(name, default=None):
    return ARGS[ARGS.index(name) + 1] if name in ARGS else default


OUT = os.path.abspath(_arg("--out", "."))
MODULE = _arg("--module", "pcaseg_addon")
INSTALL_ZIP = _arg("--install-from-disk")
TIMEOUT = float(_arg("--timeout", "240"))
SCREENSHOT = os.path.join(OUT, "gui_screenshot.png")
TAB = "PCASeg"
TICK = 0.4

status = {
    "blender": bpy.app.version_string,
    "addon_enabled": False,
    "operators": [],
    "panels": [],
    "sidebar_open": False,
    "tab_active": False,
    "tab_switches": 0,
    "decompose_called": False,
    "f3_decompose": False,
    "f3_clear_in_edit_mode": False,
    "status_texts": [],
    "cancelled": False,
    "show_screenshots": {},
    "panel_screenshot": None,
    "panel_bottom_screenshot": None,
    "plot": None,
    "decompose_result": None,
    "edits": {},
    "edit_screenshots": {},
    "decompose_seconds": None,
    "n_parts": None,
    "part_attribute": False,
    "screenshot": None,
    "installed_from_disk": None,
    "install_screenshots": [],
    "errors": [],
    "steps": [],
}
state = {"step": "wait_window", "t0": time.time(), "ticks": 0, "mark": 0.0,
         "drawn": 0.0, "obj": None, "tries": 0, "t_op": None}


def note(msg):
    status["steps"].append("%6.1fs %s" % (time.time() - state["t0"], msg))
    print("gui_session:", msg, flush=True)


def fail(msg):
    status["errors"].append(msg)
    print("gui_session: FAILED:", msg, flush=True)
    state["step"] = "quit"


def write_status():
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "status.json"), "w") as fh:
        json.dump(status, fh, indent=2)


def capture(path):
    """The window as a PNG at `path`; returns how it was taken, or None.

    screen.screenshot, unless it reads back a black window (Blender 4.x on Mesa's
    llvmpipe reads an empty front buffer although the window shows on the X server):
    then the X server's own picture of it (xwd; the window fills the screen), saved
    with Blender's PNG writer."""
    import numpy as np

    win = bpy.context.window_manager.windows[0]
    with override(win):
        bpy.ops.screen.screenshot(filepath=path)
    if os.path.exists(path):
        image = bpy.data.images.load(path)
        pixels = np.empty(image.size[0] * image.size[1] * 4, np.float32)
        image.pixels.foreach_get(pixels)
        bpy.data.images.remove(image)
        if pixels.reshape(-1, 4)[:, :3].max() > 0.05:
            return "screen.screenshot"
    xwd = shutil.which("xwd")
    if not xwd or not os.environ.get("DISPLAY"):
        return None
    data = subprocess.run([xwd, "-root", "-silent"], capture_output=True, timeout=60).stdout
    head = np.frombuffer(data[:100], ">u4")  # XWDFileHeader: 25 big-endian CARD32
    header_size, width, height, bits, bytes_per_line, ncolors = (int(head[i]) for i in (0, 4, 5, 11, 12, 19))
    if bits != 32:
        return None
    body = np.frombuffer(data, np.uint8, bytes_per_line * height, header_size + 12 * ncolors)
    bgr = body.reshape(height, bytes_per_line // 4, 4)[:, :width, :3]
    rgba = np.ones((height, width, 4), np.float32)
    rgba[..., :3] = bgr[::-1, :, ::-1] / 255.0  # Blender's rows go bottom-up
    image = bpy.data.images.new("~capture", width, height)
    image.pixels.foreach_set(rgba.ravel())
    image.filepath_raw = path
    image.file_format = "PNG"
    image.save()
    bpy.data.images.remove(image)
    return "xwd"


def view3d():
    """(window, area, window-region, ui-region) of the largest 3D Viewport."""
    best = None
    for win in bpy.context.window_manager.windows:
        for area in win.screen.areas:
            if area.type != "VIEW_3D":
                continue
            if best is None or area.width * area.height > best[1].width * best[1].height:
                best = (win, area)
    if best is None:
        return None
    win, area = best
    regions = {r.type: r for r in area.regions}
    return win, area, regions.get("WINDOW"), regions.get("UI")


def override(win, area=None, region=None):
    kw = {"window": win, "screen": win.screen}
    if area is not None:
        kw["area"] = area
    if region is not None:
        kw["region"] = region
    return bpy.context.temp_override(**kw)


def pcaseg_panel_classes():
    found, stack = [], list(bpy.types.Panel.__subclasses__())
    while stack:
        cls = stack.pop()
        stack.extend(cls.__subclasses__())
        if getattr(cls, "bl_category", "") == TAB and getattr(cls, "bl_space_type", "") == "VIEW_3D":
            found.append(cls)
    return found


def open_advanced():
    """Register the Advanced sub-panel open, so that the panel's screenshot shows it
    (Python has no call that opens a panel; a user clicks its header)."""
    classes = [getattr(bpy.types, n, None) for n in ("PCASEG_PT_advanced", "PCASEG_PT_results")]
    if None in classes:
        return
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
    classes[0].bl_options = set(classes[0].bl_options) - {"DEFAULT_CLOSED"}
    for cls in classes:  # in the add-on's order
        bpy.utils.register_class(cls)


def watch_panel_draws(classes):
    """Record when any PCASeg panel is drawn: that is how we know the tab is showing."""
    def wrap(original):
        # Exactly (self, context): Blender sizes the call from the function's
        # argument count, so no extra (default) arguments here.
        def draw(self, context):
            state["drawn"] = time.time()
            return original(self, context)

        return draw

    for cls in classes:
        cls.draw = wrap(cls.draw)


def enable_addon():
    import addon_utils

    errors = []

    def on_error(ex):
        traceback.print_exception(type(ex), ex, ex.__traceback__)
        errors.append("%s: %s" % (type(ex).__name__, ex))

    mod = addon_utils.enable(MODULE, default_set=True, handle_error=on_error)
    if mod is None or errors:
        fail("could not enable add-on %r: %s" % (MODULE, "; ".join(errors) or "not found"))
        return False
    status["addon_enabled"] = True
    ops = getattr(bpy.ops, "pcaseg", None)
    status["operators"] = sorted(n for n in dir(ops) if not n.startswith("_")) if ops else []
    note("add-on %s enabled from %s; operators %s"
         % (MODULE, os.path.dirname(mod.__file__), status["operators"]))
    if "decompose" not in status["operators"]:
        fail("bpy.ops.pcaseg.decompose is not registered after enabling the add-on")
        return False
    return True


def add_mesh():
    for obj in list(bpy.data.objects):
        if obj.type == "MESH":
            bpy.data.objects.remove(obj)
    try:
        repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        if repo not in sys.path:
            sys.path.append(repo)  # last: the installed add-on must not be shadowed
        from bench.creatures import make_creature

        creature = make_creature(n_limbs=5, seed=3, resolution=48)
        mesh = bpy.data.meshes.new("Creature")
        mesh.from_pydata(creature.vertices.tolist(), [], creature.faces.tolist())
        mesh.update()
        obj = bpy.data.objects.new("Creature", mesh)
        source = "make_creature(n_limbs=5, seed=3)"
    except ImportError:
        mesh = bpy.data.meshes.new("Suzanne")
        import bmesh

        bm = bmesh.new()
        bmesh.ops.create_monkey(bm)
        bm.to_mesh(mesh)
        bm.free()
        obj = bpy.data.objects.new("Suzanne", mesh)
        source = "Suzanne (no creature generator)"
    bpy.context.scene.collection.objects.link(obj)
    # A modifier that changes nothing, so that the results carry a note (the panel's
    # picture shows how notes wrap).
    obj.modifiers.new("Bend", "SIMPLE_DEFORM").angle = 0.0
    bpy.context.view_layer.update()
    for other in bpy.context.scene.objects:
        if other is not None and other != obj:
            other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    state["obj"] = obj.name
    note("mesh %s: %s, %d faces" % (obj.name, source, len(obj.data.polygons)))


def step():
    state["ticks"] += 1
    try:
        if time.time() - state["t0"] > TIMEOUT:
            fail("watchdog: gave up after %.0f s in step %r" % (TIMEOUT, state["step"]))
        globals()["do_" + state["step"]]()
    except Exception as ex:  # printed: the test fails on the traceback
        traceback.print_exc()
        sys.stdout.flush()
        status["errors"].append("%s in step %s: %s" % (type(ex).__name__, state["step"], ex))
        state["step"] = "quit"
    if state["step"] == "done":
        return None
    return TICK


def do_wait_window():
    if view3d() and state["ticks"] >= 3:
        state["step"] = "dismiss_splash"


def do_dismiss_splash():
    # The splash screen (Quick Setup on a fresh profile) grabs all input: close it
    # with Esc, as a user would.
    win = view3d()[0]
    x, y = win.width // 2, win.height // 2
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    win.event_simulate(type="ESC", value="PRESS", x=x, y=y)
    win.event_simulate(type="ESC", value="RELEASE", x=x, y=y)
    note("splash screen dismissed (Esc)")
    state["step"] = "install_open" if INSTALL_ZIP else "setup"


def _area(kind):
    win = bpy.context.window_manager.windows[0]
    areas = [a for a in win.screen.areas if a.type == kind]
    return win, (max(areas, key=lambda a: a.width * a.height) if areas else None)


def _window_region(area):
    return next(r for r in area.regions if r.type == "WINDOW")


def _install_shot(name):
    path = os.path.join(OUT, name)
    how = capture(path)
    if how:
        status["install_screenshots"].append(path)
        note("screenshot %s (%s)" % (path, how))
    else:
        fail("no screenshot written to %s" % path)


def do_install_open():
    # Edit > Preferences > Get Extensions, shown in the 3D Viewport's area; file
    # browsers fill the window (not a new one), so they show in screenshots.
    prefs = bpy.context.preferences
    prefs.view.filebrowser_display_type = "SCREEN"
    win, area, region, ui = view3d()
    area.type = "PREFERENCES"
    prefs.active_section = "EXTENSIONS"
    note("Preferences > Get Extensions in the main window")
    state["wait_until"] = state["ticks"] + 3
    state["step"] = "install_invoke"


def do_install_invoke():
    if state["ticks"] < state["wait_until"]:
        return
    win, area = _area("PREFERENCES")
    with override(win, area, _window_region(area)):
        result = bpy.ops.extensions.package_install_files("INVOKE_DEFAULT")  # Install from Disk...
    note("Install from Disk (extensions.package_install_files): %s" % sorted(result))
    state["wait_until"] = state["ticks"] + 3
    state["step"] = "install_choose"


def do_install_choose():
    if state["ticks"] < state["wait_until"]:
        return
    win, area = _area("FILE_BROWSER")
    if area is None:
        fail("no file browser after Install from Disk")
        return
    params = area.spaces.active.params
    params.directory = os.path.dirname(INSTALL_ZIP).encode()
    params.filename = os.path.basename(INSTALL_ZIP)
    params.display_type = "LIST_VERTICAL"
    with override(win, area, _window_region(area)):
        bpy.ops.file.refresh()
    note("file browser in %s, %s chosen" % (os.path.dirname(INSTALL_ZIP), params.filename))
    state["wait_until"] = state["ticks"] + 3
    state["step"] = "install_execute"


def do_install_execute():
    if state["ticks"] < state["wait_until"]:
        return
    _install_shot("install_file_browser.png")
    win, area = _area("FILE_BROWSER")
    with override(win, area, _window_region(area)):
        result = bpy.ops.file.execute()  # the file browser's "Install from Disk" button
    note("Install from Disk button: %s" % sorted(result))
    state["wait_until"] = state["ticks"] + 4
    state["step"] = "install_check"


def do_install_check():
    if state["ticks"] < state["wait_until"]:
        return
    win, area = _area("PREFERENCES")
    if area is None:
        fail("the Preferences did not come back after the file browser")
        return
    installed = MODULE in bpy.context.preferences.addons
    if not installed and state["ticks"] < state["wait_until"] + 50:
        return  # enabling on install can take a few ticks more
    status["installed_from_disk"] = installed
    note("after Install from Disk: %s %s" % (MODULE, "enabled" if installed else "NOT enabled"))
    if not installed:
        fail("%s is not enabled after Install from Disk (enable on install)" % MODULE)
        return
    wm = bpy.context.window_manager
    if hasattr(wm, "extension_search"):
        wm.extension_search = "PCASeg"  # the list filtered down to it
    area.tag_redraw()
    state["wait_until"] = state["ticks"] + 3
    state["step"] = "install_back"


def do_install_back():
    if state["ticks"] < state["wait_until"]:
        return
    _install_shot("install_installed.png")
    win, area = _area("PREFERENCES")
    area.type = "VIEW_3D"
    note("back to the 3D Viewport")
    state["step"] = "setup"


def record_status_texts():
    """Keep every status-bar text the add-on sets (Python cannot read it back)."""
    status_text_set = bpy.types.WorkSpace.status_text_set

    def recorded(self, text):
        if text and (not status["status_texts"] or status["status_texts"][-1] != text):
            status["status_texts"].append(text)
        return status_text_set(self, text)

    bpy.types.WorkSpace.status_text_set = recorded


def do_setup():
    record_status_texts()
    if not enable_addon():
        return
    classes = pcaseg_panel_classes()
    status["panels"] = sorted(c.__name__ for c in classes)
    if not classes:
        fail("no 3D Viewport panel with bl_category %r is registered" % TAB)
        return
    watch_panel_draws(classes)
    open_advanced()
    add_mesh()
    win, area, region, ui = view3d()
    area.spaces.active.show_region_ui = True
    status["sidebar_open"] = True
    area.tag_redraw()
    with override(win, area, region):
        bpy.ops.view3d.view_selected()
    state["mark"] = time.time()
    state["step"] = "find_tab"
    note("sidebar opened at its default width (%d px); panels %s"
         % (ui.width if ui else -1, status["panels"]))


def do_find_tab():
    win, area, region, ui = view3d()
    if state["drawn"] > state["mark"]:
        status["tab_active"] = True
        note("PCASeg tab showing after %d tab switch(es)" % status["tab_switches"])
        state["step"] = "decompose"
        return
    wheel_tries, click_tries = 2 * 12, 2 * 30  # a draw can lag a tick; at most ~12 tabs
    if state["tries"] >= wheel_tries + click_tries:
        fail("the sidebar never showed the %r tab (%d switches)" % (TAB, status["tab_switches"]))
        return
    state["tries"] += 1
    if state["tries"] % 2:  # give the region one tick to redraw before switching again
        return
    if ui is None or ui.width < 10:
        fail("the 3D Viewport has no visible sidebar region")
        return
    # The mouse wheel over the sidebar's tab column (its right edge, level with the
    # first tab) flips to the next tab (Blender 3.x); where it does not (4.x), click
    # down the tab column, a tab's height at a time, as a user would. There are no
    # buttons there to edit.
    scale = bpy.context.preferences.system.ui_scale
    x = ui.x + ui.width - max(4, int(8 * scale))
    if state["tries"] <= wheel_tries:
        y = ui.y + ui.height - int(40 * scale)
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        win.event_simulate(type="WHEELDOWNMOUSE", value="PRESS", x=x, y=y)
    else:
        y = ui.y + ui.height - int((20 + 12 * (state["tries"] - wheel_tries) // 2) * scale)
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
        win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x, y=y)
    status["tab_switches"] += 1
    state["mark"] = time.time()
    area.tag_redraw()


def type_text(win, text, x, y):
    for ch in text:
        kind = "SPACE" if ch == " " else ch.upper()
        win.event_simulate(type=kind, value="PRESS", unicode=ch, x=x, y=y)
        win.event_simulate(type=kind, value="RELEASE", x=x, y=y)


def f3_search(text, shot):
    """F3 over the viewport, type text, screenshot the search menu, Enter: what a user
    does to find a command. Returns after queueing the events (they run on later ticks)."""
    win, area, region, ui = view3d()
    x, y = region.x + region.width // 3, region.y + region.height // 2
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    win.event_simulate(type="F3", value="PRESS", x=x, y=y)
    win.event_simulate(type="F3", value="RELEASE", x=x, y=y)
    state["search"] = dict(text=text, shot=shot, phase=0, x=x, y=y)


def search_tick():
    """Advance the F3 search one phase a tick; True once Enter has been pressed."""
    win = view3d()[0]
    srch = state["search"]
    if srch["phase"] == 0:
        type_text(win, srch["text"], srch["x"], srch["y"])
    elif srch["phase"] == 2:
        path = os.path.join(OUT, srch["shot"])
        note("F3 search for %r: screenshot %s (%s)" % (srch["text"], path, capture(path)))
    elif srch["phase"] == 3:
        win.event_simulate(type="RET", value="PRESS", x=srch["x"], y=srch["y"])
        win.event_simulate(type="RET", value="RELEASE", x=srch["x"], y=srch["y"])
        return True
    srch["phase"] += 1
    return False


def do_decompose():
    win, area, region, ui = view3d()
    with override(win, area, region):
        if not bpy.ops.pcaseg.decompose.poll():
            fail("bpy.ops.pcaseg.decompose.poll() is False with a mesh selected in Object Mode")
            return
    f3_search("decompose", "f3_search.png")
    state["step"] = "search_decompose"


def do_search_decompose():
    if search_tick():
        status["decompose_called"] = True
        state["t_op"] = time.time()
        note("F3 'decompose' + Enter")
        state["step"] = "wait_result"


def do_wait_result():
    mesh = bpy.data.objects[state["obj"]].data
    if "pcaseg_part" not in mesh.attributes:
        if time.time() - state["t_op"] > 120:
            fail("no pcaseg_part attribute 120 s after F3 'decompose' + Enter: the search "
                 "did not find and run Decompose")
        return
    status["part_attribute"] = True
    status["f3_decompose"] = True
    status["decompose_seconds"] = round(time.time() - state["t_op"], 2)
    values = [0] * len(mesh.polygons)
    mesh.attributes["pcaseg_part"].data.foreach_get("value", values)
    status["n_parts"] = max(values) if values else 0
    note("results written: %d part(s) besides the body" % status["n_parts"])
    win, area, region, ui = view3d()
    for a in win.screen.areas:
        a.tag_redraw()
    state["step"] = "status_finished"


def status_bar():
    """The status bar is a global area, not one of the screen's: the window's bottom strip."""
    import types

    win = view3d()[0]
    height = int(26 * bpy.context.preferences.system.ui_scale)
    return types.SimpleNamespace(x=0, y=0, width=win.width // 2, height=height)


def do_status_finished():
    """The summary in the status bar, one tick after the results (it stays a few seconds)."""
    win, area, region, ui = view3d()
    path = os.path.join(OUT, "finished_full.png")
    capture(path)
    crop(path, "status-finished.png", status_bar())
    os.remove(path)
    state["settle"] = state["ticks"]
    state["step"] = "settle"


def do_settle():
    # Let the modal operator finish and the panel redraw with the results.
    if state["ticks"] - state["settle"] >= 5:
        state["step"] = "screenshot"


def do_screenshot():
    win, area, region, ui = view3d()
    os.makedirs(OUT, exist_ok=True)
    how = capture(SCREENSHOT)
    if how:
        status["screenshot"] = SCREENSHOT
        note("screenshot %s (%d bytes, %s)" % (SCREENSHOT, os.path.getsize(SCREENSHOT), how))
    else:
        fail("screen.screenshot wrote no file")
        return
    status["panel_screenshot"] = crop(SCREENSHOT, "panel.png", ui)
    scroll_sidebar(ui, "WHEELDOWNMOUSE")
    state["step"] = "panel_bottom"
    state["settle"] = state["ticks"]


def scroll_sidebar(ui, wheel, notches=15):
    win = view3d()[0]
    x, y = ui.x + ui.width // 2, ui.y + ui.height // 2
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    for _ in range(notches):
        win.event_simulate(type=wheel, value="PRESS", x=x, y=y)
    # Away from the buttons again: a mouse resting on one shows its tooltip in the shot.
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=max(ui.x - 300, 10), y=y)


def do_panel_bottom():
    """The rest of the panel (the results), scrolled into view."""
    if state["ticks"] - state["settle"] < 3:
        return
    win, area, region, ui = view3d()
    path = os.path.join(OUT, "panel_full_bottom.png")
    capture(path)
    status["panel_bottom_screenshot"] = crop(path, "panel-results.png", ui)
    os.remove(path)
    scroll_sidebar(ui, "WHEELUPMOUSE")
    state["shows"] = ["PARTS", "PROTRUSION", "C1", "OFF"]
    state["step"] = "show"
    state["settle"] = state["ticks"]


def crop(path, name, region, right=None):
    """Save the part of the window screenshot `path` under `region` (up to x = right) as
    OUT/name; returns its path."""
    import numpy as np

    image = bpy.data.images.load(path)
    w, h = image.size
    pixels = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(pixels)
    x0, y0 = region.x, region.y
    x1 = right if right is not None else region.x + region.width
    y1 = region.y + region.height
    out = bpy.data.images.new(name, x1 - x0, y1 - y0)
    # Both bottom row first.
    out.pixels.foreach_set(pixels.reshape(h, w, 4)[y0:y1, x0:x1].ravel())
    out.filepath_raw = os.path.join(OUT, name)
    out.file_format = "PNG"
    out.save()
    bpy.data.images.remove(out)
    bpy.data.images.remove(image)
    note("cropped %s (%dx%d)" % (name, x1 - x0, y1 - y0))
    return os.path.join(OUT, name)


def do_show():
    """Each Show choice in turn: set it, let the viewport redraw, screenshot, crop."""
    if state["ticks"] - state["settle"] < 3:
        return
    win, area, region, ui = view3d()
    obj = bpy.data.objects[state["obj"]]
    if state.get("showing"):
        mode = state["showing"]
        path = os.path.join(OUT, "show_full_%s.png" % mode.lower())
        capture(path)
        status["show_screenshots"][mode] = crop(path, "show-%s.png" % mode.lower(), area)
        os.remove(path)
    if not state["shows"]:
        state["step"] = "plot"
        return
    mode = state["shows"].pop(0)
    obj.pcaseg.display = mode
    state["showing"] = mode
    for a in win.screen.areas:
        a.tag_redraw()
    state["settle"] = state["ticks"]


def do_plot():
    image = bpy.data.objects[state["obj"]].pcaseg.pca_image
    if image is None:
        fail("Decompose made no PCA plot")
        return
    path = os.path.join(OUT, "pca-plot.png")
    image.filepath_raw = path
    image.file_format = "PNG"
    image.save()
    status["plot"] = path
    note("PCA plot saved: %s" % path)
    obj = bpy.data.objects[state["obj"]]
    obj.pcaseg.display = "PARTS"
    state["edits"] = list(EDITS)
    state["settle"] = state["ticks"]
    state["step"] = "edit"


# --- the hand edits, each pressed as its button does (INVOKE_DEFAULT in the viewport) ---

def _edit_check(name):
    """Record the edit: every face's part is its leaf's level-1 node, one more hand edit."""
    obj = bpy.data.objects[state["obj"]]
    mesh, parts = obj.data, obj.pcaseg.parts
    leaves = [0] * len(mesh.polygons)
    labels = [0] * len(mesh.polygons)
    mesh.attributes["pcaseg_leaf"].data.foreach_get("value", leaves)
    mesh.attributes["pcaseg_part"].data.foreach_get("value", labels)
    top = []
    for p in parts:
        top.append(p.label if p.parent <= 0 else top[p.parent])
    agree = all(top[leaf] == label for leaf, label in zip(leaves, labels))
    done = obj.pcaseg.hand_edits
    status["edits"][name] = dict(ok=agree and done == state["edits_done"] + 1,
                                 parts=[p.name for p in parts], hand_edits=done)
    state["edits_done"] = done
    note("%s: %d nodes, outputs agree: %s, hand edits %d" % (name, len(parts), agree, done))


def _edit_shot(name):
    win, area, region, ui = view3d()
    path = os.path.join(OUT, "edit_full.png")
    capture(path)
    shot = crop(path, "edit-%s.png" % name, area)
    os.remove(path)
    status["edit_screenshots"][name] = shot


def _row(obj, node):
    return next(i for i, p in enumerate(obj.pcaseg.parts) if p.label == node)


def _centres(obj, node):
    """Centres (world) of node's faces, nearest the body first."""
    import numpy as np

    mesh = obj.data
    leaves = np.empty(len(mesh.polygons), np.int32)
    mesh.attributes["pcaseg_leaf"].data.foreach_get("value", leaves)
    centres = np.empty(len(mesh.polygons) * 3, np.float32)
    mesh.polygons.foreach_get("center", centres)
    centres = centres.reshape(-1, 3)
    body = centres[leaves == 0].mean(0)
    own = centres[leaves == node]
    return own[np.argsort(np.linalg.norm(own - body, axis=1))], centres, leaves


def edit_merge(obj, win, area, region):
    obj.pcaseg.active_part = len(obj.pcaseg.parts) - 1  # the last node: into its parent
    bpy.ops.pcaseg.merge_parts("INVOKE_DEFAULT")
    return True


def edit_split(obj, win, area, region):
    own, _, _ = _centres(obj, 1)
    bpy.context.scene.cursor.location = obj.matrix_world @ __import__("mathutils").Vector(
        own[len(own) // 2].tolist())
    obj.pcaseg.active_part = _row(obj, 1)
    bpy.ops.pcaseg.split_part("INVOKE_DEFAULT", at="CURSOR")
    return True


def edit_move_cut(obj, win, area, region):
    """Press Move Cut, drag the mouse to the right over four ticks (a live re-cut each),
    screenshot while dragging, click to confirm."""
    phase = state.setdefault("drag", 0)
    x, y = region.x + region.width // 3, region.y + region.height // 2
    if phase == 0:
        obj.pcaseg.active_part = _row(obj, 2)
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    elif phase == 1:
        bpy.ops.pcaseg.move_cut("INVOKE_DEFAULT")
    elif phase <= 5:
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x + 30 * (phase - 1), y=y)
    elif phase == 6:
        _edit_shot("move-cut-live")
    else:
        win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x + 120, y=y)
        win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x + 120, y=y)
        return True
    state["drag"] = phase + 1
    return False


def edit_cut_slider(obj, win, area, region):
    """The results list's Cut slider of Part 3, set step by step as dragging it does (a
    live re-cut each), a screenshot while live; the undo step its release pushes (a live
    state) undone and redone; then every output written once the slide settles."""
    phase = state.setdefault("slider", 0)
    row = _row(obj, 3)
    if phase == 0:
        obj.pcaseg.active_part = row
        state["slider_leaves"] = _centres(obj, 3)[2].tolist()
        bpy.ops.ed.undo_push(message="Before the slide")
        scroll_sidebar(view3d()[3], "WHEELUPMOUSE", notches=30)  # from the top:
        scroll_sidebar(view3d()[3], "WHEELDOWNMOUSE", notches=8)  # the list and the slider
    elif phase <= 4:
        obj.pcaseg.cut_offset = -0.2 * phase  # into the body
    elif phase == 5:
        _edit_shot("cut-slider-live")
        status["cut_slider_live"] = bool(obj.pcaseg.cut_pending)
        bpy.ops.ed.undo_push(message="Cut of Part 3")  # what the slider's release pushes
    elif phase == 6:
        bpy.ops.ed.undo()
    elif phase == 7:
        obj = bpy.data.objects[state["obj"]]
        status["cut_slider_undone"] = (not obj.pcaseg.cut_pending and
                                       _centres(obj, 3)[2].tolist() == state["slider_leaves"])
        bpy.ops.ed.redo()  # the live state back: finished at once (edits' redo_post)
    elif not bpy.data.objects[state["obj"]].pcaseg.cut_pending:
        obj = bpy.data.objects[state["obj"]]
        status["cut_slider_offset"] = round(obj.pcaseg.parts[row].cut_offset, 3)
        note("Cut slider: live %s, undone %s, offset %s after redo" % (
            status["cut_slider_live"], status["cut_slider_undone"], status["cut_slider_offset"]))
        return True
    elif phase > 40:
        note("Cut slider: the live cut was never finished")
        return True
    state["slider"] = phase + 1
    return False


def _button_path(win, area, ui):
    """The data path of the button under the mouse ('' if none): Blender's own Copy Data
    Path, the one hit test a script has."""
    wm = bpy.context.window_manager
    wm.clipboard = ""
    try:
        with override(win, area, ui):
            bpy.ops.ui.copy_data_path_button()
    except RuntimeError:
        return ""
    return wm.clipboard


def edit_cut_slider_drag(obj, win, area, region):
    """Part 2's Cut slider dragged with the mouse, as a user does: found under the list (the
    mouse moved over it until Copy Data Path names pcaseg.cut_offset), pressed, dragged
    left over four ticks (each a live re-cut), released. Then one undo must bring back
    the state before the drag: Blender pushes one undo step per drag, at the release."""
    ui = view3d()[3]
    phase = state.setdefault("drag_slider", 0)
    found = state.get("slider_at")
    if phase == 0:
        obj.pcaseg.active_part = _row(obj, 2)  # (another part: Part 3's slide goes on)
        state["drag_before"] = (_centres(obj, 2)[2].tolist(),
                                round(obj.pcaseg.cut_offset, 3), obj.pcaseg.hand_edits)
        bpy.ops.ed.undo_push(message="Before the drag")
        # Where the slider showed in edit-cut-slider-live.png (the same scroll), then near.
        x, y = area.x + 1195, area.y + area.height - 555
        state["slider_tries"] = [(x, y + d) for d in (0, -8, 8, -16, 16, -24, 24, -32, 32)]
    elif found is None and phase % 2 == 1:
        if not state["slider_tries"]:
            status["slider_drag"] = dict(found=False)
            note("Cut slider drag: the slider was not found under the mouse")
            return True
        x, y = state["slider_tries"].pop(0)
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        state["slider_try"] = (x, y)
    elif found is None:
        path = _button_path(win, area, ui)
        if path.endswith("cut_offset"):
            state["slider_at"] = state["slider_try"]
            state["drag_phase0"] = phase
    else:
        x, y = found
        k = phase - state["drag_phase0"]
        live = bpy.data.objects[state["obj"]].pcaseg
        status.setdefault("slider_drag_trace", []).append(
            (k, live.hand_edits, bool(live.cut_pending), round(live.cut_offset, 3)))
        if k == 1:
            win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
        elif k <= 6:
            # (What the events of the tick before did: the first move starts the drag.)
            status.setdefault("slider_drag_live", []).append(
                (bool(obj.pcaseg.cut_pending), round(obj.pcaseg.cut_offset, 3)))
            if k <= 5:
                win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x - 25 * k, y=y)
            else:
                win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x - 125, y=y)
                win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=max(ui.x - 300, 10), y=y)
        elif k == 7:
            _edit_shot("cut-slider-drag")
            state["drag_after"] = round(obj.pcaseg.cut_offset, 3)
        elif k == 8:
            with override(win, area, region):
                bpy.ops.ed.undo()
        elif k == 9:
            obj = bpy.data.objects[state["obj"]]
            now = (_centres(obj, 2)[2].tolist(), round(obj.pcaseg.cut_offset, 3),
                   obj.pcaseg.hand_edits)
            status["slider_drag"] = dict(found=True, before=state["drag_before"][1],
                                         after=state["drag_after"],
                                         one_undo_restores=now == state["drag_before"])
            with override(win, area, region):
                bpy.ops.ed.redo()
        elif not bpy.data.objects[state["obj"]].pcaseg.cut_pending:
            obj = bpy.data.objects[state["obj"]]
            status["slider_drag"]["after_redo"] = round(obj.pcaseg.cut_offset, 3)
            note("Cut slider drag: %s" % status["slider_drag"])
            return True
    state["drag_slider"] = phase + 1
    return False


def edit_assign(obj, win, area, region):
    """In Edit Mode: select the body's faces around Part 3's border, screenshot, Assign to
    Part (Part 3 active)."""
    import importlib

    import numpy as np

    phase = state.setdefault("assign", 0)
    if phase == 0:
        own, centres, leaves = _centres(obj, 3)
        reach = 0.6 * np.linalg.norm(own[0] - own[len(own) // 2])  # a third of the limb
        near = np.linalg.norm(centres - own[0], axis=1) < reach
        select = importlib.import_module(MODULE + ".operators.select_part")
        select.set_face_selection(obj.data, near & (leaves == 0))
        obj.pcaseg.active_part = _row(obj, 3)
        bpy.ops.object.mode_set(mode="EDIT")
        bpy.context.tool_settings.mesh_select_mode = (False, False, True)
        scroll_sidebar(view3d()[3], "WHEELDOWNMOUSE")  # the edit tools into view
    elif phase == 1:
        _edit_shot("assign-selected")
    elif phase == 2:
        bpy.ops.pcaseg.assign_to_part("INVOKE_DEFAULT")
    else:
        _edit_shot("assign-edit-mode")
        bpy.ops.object.mode_set(mode="OBJECT")  # (the check reads the mesh's attributes)
        return True
    state["assign"] = phase + 1
    return False


def edit_redecompose(obj, win, area, region):
    """Re-decompose the body (whose tail Merge Parts gave back to it): its dialog (a
    screenshot), then OK (Enter)."""
    phase = state.setdefault("redecompose", 0)
    x, y = region.x + region.width // 2, region.y + region.height // 2
    if phase == 0:
        bpy.ops.object.mode_set(mode="OBJECT")
        obj.pcaseg.active_part = _row(obj, 0)
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        bpy.ops.pcaseg.redecompose_part("INVOKE_DEFAULT")
    elif phase == 1:
        _edit_shot("redecompose-dialog")
        win.event_simulate(type="RET", value="PRESS", x=x, y=y)
        win.event_simulate(type="RET", value="RELEASE", x=x, y=y)
    elif obj.pcaseg.hand_edits > state["edits_done"]:
        return True
    elif phase > 40:  # the dialog did not take Enter: press OK by script
        note("re-decompose dialog: no OK from Enter; run with the dialog's settings")
        bpy.ops.pcaseg.redecompose_part("EXEC_DEFAULT")
        return True
    state["redecompose"] = phase + 1
    return False


def do_ask_before_decompose():
    """Decompose on a hand-edited result asks first: the question (a screenshot), Esc, and
    the hand edits are still there."""
    if state["ticks"] - state["settle"] < 2:
        return
    win, area, region, ui = view3d()
    obj = bpy.data.objects[state["obj"]]
    phase = state.setdefault("ask", 0)
    x, y = region.x + region.width // 2, region.y + region.height // 2
    if phase == 0:
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        with override(win, area, region):
            bpy.ops.pcaseg.decompose("INVOKE_DEFAULT")
    elif phase == 1:
        _edit_shot("decompose-asks")
        win.event_simulate(type="ESC", value="PRESS", x=x, y=y)
        win.event_simulate(type="ESC", value="RELEASE", x=x, y=y)
    else:
        status["decompose_asked"] = obj.pcaseg.hand_edits == state["edits_done"] > 0
        note("Decompose asked before dropping %d hand edits; Esc kept them: %s"
             % (state["edits_done"], status["decompose_asked"]))
        with override(win, area, region):
            bpy.ops.object.mode_set(mode="EDIT")
        state["step"] = "clear_in_edit_mode"
    state["ask"] = phase + 1
    state["settle"] = state["ticks"]


EDITS = [("merge", edit_merge), ("split", edit_split), ("move-cut", edit_move_cut),
         ("assign", edit_assign), ("redecompose", edit_redecompose),
         ("cut-slider", edit_cut_slider), ("cut-slider-drag", edit_cut_slider_drag)]


def do_edit():
    """One edit after another: act (a few ticks for the interactive ones), let the
    viewport redraw, check the outputs, screenshot."""
    if state["ticks"] - state["settle"] < 2:
        return
    win, area, region, ui = view3d()
    obj = bpy.data.objects[state["obj"]]
    status.setdefault("edits", {})
    status.setdefault("edit_screenshots", {})
    state.setdefault("edits_done", obj.pcaseg.hand_edits)
    if state.get("acted"):
        name = state.pop("acted")
        _edit_check(name)
        _edit_shot(name)
    if not state["edits"]:
        state["step"] = "ask_before_decompose"
        return
    name, act = state["edits"][0]
    with override(win, area, region):
        finished = act(obj, win, area, region)
    if finished:
        state["edits"].pop(0)
        state["acted"] = name
        for a in win.screen.areas:
            a.tag_redraw()
    state["settle"] = state["ticks"] - (0 if finished else 1)


def do_clear_in_edit_mode():
    if state["ticks"] - state["settle"] < 2:
        return
    if "search" not in state or state["search"]["text"] != "clear decomposition":
        f3_search("clear decomposition", "f3_search_edit_mode.png")
        return
    if search_tick():
        state["t_op"] = time.time()
        state["step"] = "wait_cleared"


def do_wait_cleared():
    obj = bpy.data.objects[state["obj"]]
    if obj.pcaseg.has_result:
        if time.time() - state["t_op"] > 30:
            fail("F3 'clear decomposition' + Enter in Edit Mode did not run Clear")
        return
    status["f3_clear_in_edit_mode"] = obj.mode == "EDIT"
    note("F3 'clear decomposition' in Edit Mode cleared the result (mode %s)" % obj.mode)
    win, area, region, ui = view3d()
    with override(win, area, region):
        bpy.ops.object.mode_set(mode="OBJECT")
        obj.pcaseg.iterations = 5000  # a long run, to press Esc in
        bpy.ops.pcaseg.decompose("INVOKE_DEFAULT")
    state["t_op"] = time.time()
    state["step"] = "cancel"


def do_cancel():
    """Esc during a long run: nothing is written, and the status bar says so."""
    win, area, region, ui = view3d()
    obj = bpy.data.objects[state["obj"]]
    if "esc" not in state:
        if time.time() - state["t_op"] < 1.5:
            return
        x, y = region.x + region.width // 3, region.y + region.height // 2
        win.event_simulate(type="ESC", value="PRESS", x=x, y=y)
        win.event_simulate(type="ESC", value="RELEASE", x=x, y=y)
        state["esc"] = state["ticks"]
        return
    if not any("cancelled" in t for t in status["status_texts"]):
        if state["ticks"] - state["esc"] > 100:
            fail("no 'cancelled' message in the status bar after Esc")
        return
    path = os.path.join(OUT, "cancelled_full.png")
    capture(path)
    crop(path, "status-cancelled.png", status_bar())
    os.remove(path)
    status["cancelled"] = not obj.pcaseg.has_result and "pcaseg_part" not in obj.data.attributes
    note("Esc cancelled Decompose; status texts: %s" % status["status_texts"][-2:])
    state["step"] = "quit"


def do_quit():
    if status["screenshot"] is None:  # a picture of what went wrong
        try:
            path = os.path.join(OUT, "gui_failure.png")
            note("failure screenshot %s (%s)" % (path, capture(path)))
        except Exception as ex:
            note("no failure screenshot: %s" % ex)
    write_status()
    note("quitting")
    state["step"] = "done"
    win = bpy.context.window_manager.windows[0]
    with override(win):
        bpy.ops.wm.quit_blender()


bpy.app.timers.register(step, first_interval=1.0, persistent=True)
print("gui_session: started, output in", OUT, flush=True)
