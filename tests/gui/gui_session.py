"""Startup script for the GUI test (tests/gui/test_gui_screenshot.py).

Run by Blender with a real window (Debian's blender under Xvfb):

    blender --factory-startup --enable-event-simulate -setaudio None \
        --python tests/gui/gui_session.py -- --out DIR [--module pcaseg_addon]

Driven by a timer once the window is up, it does what a user would do:
enable the add-on (installed in $BLENDER_USER_SCRIPTS/addons by the test),
add a creature mesh, open the 3D Viewport sidebar (N), switch it to the
PCASeg tab (the mouse wheel over the sidebar's tabs, simulated events, until a PCASeg
panel is drawn), run Decompose from the viewport, wait for its results,
take a screenshot of the window, write DIR/status.json and quit.

Any Python error is printed with its traceback (the test fails on it) and
recorded in status.json; a watchdog quits after --timeout seconds.
"""

import json
import os
import sys
import time
import traceback

import bpy

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def _arg(name, default=None):
    return ARGS[ARGS.index(name) + 1] if name in ARGS else default


OUT = os.path.abspath(_arg("--out", "."))
MODULE = _arg("--module", "pcaseg_addon")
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
    "decompose_result": None,
    "decompose_seconds": None,
    "n_parts": None,
    "part_attribute": False,
    "screenshot": None,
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
    state["step"] = "setup"


def do_setup():
    if not enable_addon():
        return
    classes = pcaseg_panel_classes()
    status["panels"] = sorted(c.__name__ for c in classes)
    if not classes:
        fail("no 3D Viewport panel with bl_category %r is registered" % TAB)
        return
    watch_panel_draws(classes)
    add_mesh()
    win, area, region, ui = view3d()
    area.spaces.active.show_region_ui = True
    status["sidebar_open"] = True
    area.tag_redraw()
    state["step"] = "widen_sidebar"
    note("sidebar opened; panels %s" % status["panels"])


WIDEN_OFFSETS = (8, 4, 1, 12)  # px inside the region's left edge where its resize zone may be


def do_widen_sidebar():
    # Drag the sidebar's left edge outwards, as a user would, so that the labels are
    # not cut off in the picture. Cosmetic: after a few tries, go on regardless.
    win, area, region, ui = view3d()
    if ui is None or ui.width < 10:
        return  # not laid out yet
    wid = state.setdefault("widen", {"try": 0, "phase": 0, "width": ui.width})
    scale = bpy.context.preferences.system.ui_scale
    y = ui.y + ui.height - int(60 * scale)
    if wid["phase"] == 0:
        if ui.width > wid["width"] + 40 or wid["try"] >= len(WIDEN_OFFSETS):
            note("sidebar width %d -> %d px" % (wid["width"], ui.width))
            with override(win, area, region):
                bpy.ops.view3d.view_selected()
            state["mark"] = time.time()
            state["step"] = "find_tab"
            return
        x = ui.x + int(WIDEN_OFFSETS[wid["try"]] * scale)
        wid["x"] = x
        win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
        win.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
        wid["phase"] = 1
    elif wid["phase"] == 1:
        for dx in range(10, 201, 10):
            win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=wid["x"] - dx, y=y)
        wid["phase"] = 2
    else:
        win.event_simulate(type="LEFTMOUSE", value="RELEASE", x=wid["x"] - 200, y=y)
        wid["phase"] = 0
        wid["try"] += 1


def do_find_tab():
    win, area, region, ui = view3d()
    if state["drawn"] > state["mark"]:
        status["tab_active"] = True
        note("PCASeg tab showing after %d tab switch(es)" % status["tab_switches"])
        state["step"] = "decompose"
        return
    if state["tries"] >= 2 * 12:  # a draw can lag a tick; at most ~12 tabs
        fail("the sidebar never showed the %r tab (%d switches)" % (TAB, status["tab_switches"]))
        return
    state["tries"] += 1
    if state["tries"] % 2:  # give the region one tick to redraw before switching again
        return
    if ui is None or ui.width < 10:
        fail("the 3D Viewport has no visible sidebar region")
        return
    # The mouse wheel over the sidebar's tab column (its right edge, level with the
    # first tab) flips to the next tab; there are no buttons there to edit.
    scale = bpy.context.preferences.system.ui_scale
    x = ui.x + ui.width - max(4, int(6 * scale))
    y = ui.y + ui.height - int(40 * scale)
    win.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    win.event_simulate(type="WHEELDOWNMOUSE", value="PRESS", x=x, y=y)
    status["tab_switches"] += 1
    state["mark"] = time.time()
    area.tag_redraw()


def do_decompose():
    win, area, region, ui = view3d()
    with override(win, area, region):
        if not bpy.ops.pcaseg.decompose.poll():
            fail("bpy.ops.pcaseg.decompose.poll() is False with a mesh selected in Object Mode")
            return
        result = bpy.ops.pcaseg.decompose("INVOKE_DEFAULT")
    status["decompose_called"] = True
    status["decompose_result"] = sorted(result)
    state["t_op"] = time.time()
    note("Decompose invoked: %s" % sorted(result))
    if "CANCELLED" in result:
        fail("Decompose was cancelled")
        return
    state["step"] = "wait_result"


def do_wait_result():
    mesh = bpy.data.objects[state["obj"]].data
    if "pcaseg_part" not in mesh.attributes:
        if time.time() - state["t_op"] > 120:
            fail("no pcaseg_part attribute 120 s after Decompose")
        return
    status["part_attribute"] = True
    status["decompose_seconds"] = round(time.time() - state["t_op"], 2)
    values = [0] * len(mesh.polygons)
    mesh.attributes["pcaseg_part"].data.foreach_get("value", values)
    status["n_parts"] = max(values) if values else 0
    note("results written: %d part(s) besides the body" % status["n_parts"])
    win, area, region, ui = view3d()
    for a in win.screen.areas:
        a.tag_redraw()
    state["settle"] = state["ticks"]
    state["step"] = "settle"


def do_settle():
    # Let the modal operator finish and the panel redraw with the results.
    if state["ticks"] - state["settle"] >= 5:
        state["step"] = "screenshot"


def do_screenshot():
    win, area, region, ui = view3d()
    os.makedirs(OUT, exist_ok=True)
    with override(win, area, region):
        bpy.ops.screen.screenshot(filepath=SCREENSHOT)
    if os.path.exists(SCREENSHOT):
        status["screenshot"] = SCREENSHOT
        note("screenshot %s (%d bytes)" % (SCREENSHOT, os.path.getsize(SCREENSHOT)))
    else:
        fail("screen.screenshot wrote no file")
    state["step"] = "quit"


def do_quit():
    if status["screenshot"] is None:  # a picture of what went wrong
        try:
            win, area, region, ui = view3d()
            path = os.path.join(OUT, "gui_failure.png")
            with override(win, area, region):
                bpy.ops.screen.screenshot(filepath=path)
            note("failure screenshot %s" % path)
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
