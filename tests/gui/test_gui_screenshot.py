"""GUI check in a real Blender window: Debian's blender under Xvfb.

The add-on is installed the way a user installs a legacy add-on (a folder in
the user scripts' addons/, here a symlink in a throw-away profile) and enabled
with addon_utils; tests/gui/gui_session.py then opens the 3D Viewport sidebar
on the PCASeg tab, runs Decompose on a creature mesh and saves a screenshot.
The test fails on any Python error in Blender's log.

Output (kept for a person to look at): $PCASEG_GUI_OUT, or pytest's tmp dir:
gui_screenshot.png, panel.png (the sidebar at its default width), show-*.png (each Show
choice with its legend), pca-plot.png, f3_search*.png (the search menus), status-finished.png
and status-cancelled.png (the status bar after Decompose and after Esc), edit-*.png (the
viewport after each hand edit, during Move Cut's drag, Assign's selection, Re-decompose
Part's dialog), blender.log,
status.json (gui_failure.png when it fails).
"""

import json
import os
import re
import shutil
import struct
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SESSION = Path(__file__).with_name("gui_session.py")
ADDON_SRC = Path(os.environ.get("PCASEG_GUI_ADDON_SRC") or ROOT / "pcaseg_addon")
WIDTH, HEIGHT = 1600, 900
TIMEOUT = 900  # a loaded 2-core machine needs 5 minutes for the whole session

pytestmark = [pytest.mark.gui, pytest.mark.blender_binary]

# What a Python error looks like in Blender's log.
PYTHON_ERROR = re.compile(
    r"Traceback \(most recent call last\)"    # any traceback
    r"|^(?:[\w.]+\.)?\w+(?:Error|Exception): "  # its last line: "ValueError: ..."
    r"|^Exception in "                        # addon_utils: "Exception in module register()"
    r"|^Error: "                              # Blender's error reports ("Error: Python: ...")
    r"|^Python: ",                            # Python reports printed by Blender
    re.M,
)


def _operator_in_source():
    for path in ADDON_SRC.rglob("*.py"):
        if "pcaseg.decompose" in path.read_text(encoding="utf-8", errors="replace"):
            return True
    return False


def _png_size(path):
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    return struct.unpack(">II", head[16:24])


@pytest.fixture
def gui_out(tmp_path):
    out = Path(os.environ["PCASEG_GUI_OUT"]) if os.environ.get("PCASEG_GUI_OUT") else tmp_path / "gui"
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    return out


def test_sidebar_decompose_screenshot(gui_out, blender_binary):
    if not _operator_in_source():
        pytest.skip("bpy.ops.pcaseg.decompose is not implemented yet "
                    "(no 'pcaseg.decompose' operator in %s)" % ADDON_SRC)
    xvfb_run = shutil.which("xvfb-run")
    if not xvfb_run:
        pytest.skip("needs xvfb-run (apt-get install xvfb xauth)")

    # A throw-away Blender profile with the add-on installed in it.
    profile = gui_out / "profile"
    addons = profile / "scripts" / "addons"
    addons.mkdir(parents=True)
    (addons / ADDON_SRC.name).symlink_to(ADDON_SRC.resolve(), target_is_directory=True)
    (profile / "config").mkdir()
    (profile / "tmp").mkdir()
    env = dict(os.environ)
    env.update(
        BLENDER_USER_SCRIPTS=str(profile / "scripts"),
        BLENDER_USER_CONFIG=str(profile / "config"),
        TMPDIR=str(profile / "tmp"),
    )
    for var in ("PYTHONPATH", "PYTHONHOME"):
        env.pop(var, None)

    cmd = [
        xvfb_run, "-a", "-s", "-screen 0 %dx%dx24" % (WIDTH, HEIGHT),
        blender_binary, "--factory-startup", "--enable-event-simulate",
        "-setaudio", "None", "--window-geometry", "0", "0", str(WIDTH), str(HEIGHT),
        "--python-exit-code", "1", "--python", str(SESSION),
        "--", "--out", str(gui_out), "--module", ADDON_SRC.name, "--timeout", str(TIMEOUT - 60),
    ]
    rc, log_text = _run_session(cmd, env, gui_out, profile)
    if rc in (139, -11):
        # Debian's Blender 3.4 under Xvfb has crashed (SIGSEGV) once in this session on a
        # CI machine, at a step that passed on every run since (12 whole sessions, 30 cycles
        # of that step alone): the backtrace is printed and kept, and the session runs once
        # more. A crash that comes back fails the test.
        kept = gui_out / "blender-crash-first-run.log"
        kept.write_text(log_text, encoding="utf-8")
        print("GUI session: Blender crashed (exit %s), log kept in %s; running it once more"
              % (rc, kept))
        (gui_out / "status.json").unlink(missing_ok=True)
        rc, log_text = _run_session(cmd, env, gui_out, profile)

    log_path = gui_out / "blender.log"
    errors = [m.group(0) for m in PYTHON_ERROR.finditer(log_text)]
    status_path = gui_out / "status.json"
    status = json.loads(status_path.read_text()) if status_path.exists() else {}

    assert rc == 0, "Blender exited with %s (log: %s)" % (rc, log_path)
    assert not errors, "Python errors in Blender's log %s: %s" % (log_path, errors)
    assert status, "the GUI session wrote no status.json (log: %s)" % log_path
    assert not status["errors"], status["errors"]
    assert status["addon_enabled"]
    assert "decompose" in status["operators"]
    assert status["sidebar_open"] and status["tab_active"], "PCASeg tab not shown in the sidebar"
    assert status["decompose_called"] and status["part_attribute"], "Decompose wrote no results"
    assert status["n_parts"] >= 1, "Decompose found no salient part on a 5-limb creature"
    assert status["f3_decompose"], "F3 search for 'decompose' did not find and run Decompose"
    assert status["f3_clear_in_edit_mode"], "F3 in Edit Mode did not find Clear Decomposition"
    # Each hand edit, pressed as its button does, left the outputs agreeing.
    assert sorted(status["edits"]) == sorted(["merge", "split", "move-cut", "cut-slider",
                                              "cut-slider-drag", "assign", "redecompose"]), \
        status["edits"]
    # The Cut slider re-cut live, its undo step undone and redone, finished after redo.
    assert status["cut_slider_live"] and status["cut_slider_undone"]
    assert status["cut_slider_offset"] == -0.8, status
    # Dragged with the mouse: live at every step, one undo step for the whole drag.
    drag = status["slider_drag"]
    assert drag["found"] and drag["after"] < drag["before"], drag
    live = status["slider_drag_live"]  # (live cut pending, slider value) each tick
    assert all(pending for pending, _ in live[2:]), live
    # (Blender's drag starts past a threshold: the first moves change the value little.)
    assert all(a >= b for (_, a), (_, b) in zip(live, live[1:])), live
    assert live[-3][1] > live[-2][1] > live[-1][1], live  # a re-cut at each move
    assert drag["one_undo_restores"] and drag["after_redo"] == drag["after"], drag
    assert all(e["ok"] for e in status["edits"].values()), status["edits"]
    for path in status["edit_screenshots"].values():
        assert Path(path).exists(), path
    assert status.get("decompose_asked"), "Decompose did not ask before dropping hand edits"
    assert sorted(status["show_screenshots"]) == ["C1", "OFF", "PARTS", "PROTRUSION"]
    texts = status["status_texts"]
    assert any(re.match(r"PCASeg: .*\d+%", t) for t in texts), texts  # progress
    assert any(re.match(r"PCASeg: Creature: body \+ \d+ parts", t) for t in texts), texts
    assert status["cancelled"] and "cancelled" in texts[-1], texts  # Esc: said, nothing written
    for path in [status["panel_screenshot"], status["plot"], *status["show_screenshots"].values(),
                 gui_out / "status-finished.png", gui_out / "status-cancelled.png"]:
        assert Path(path).exists(), path
    assert re.search(r"^Info: .*\bparts?\b", log_text, re.M | re.I), \
        "Decompose reported nothing (no 'Info: ... parts' line in %s)" % log_path

    shot = gui_out / "gui_screenshot.png"
    assert shot.exists(), "no screenshot"
    w, h = _png_size(shot)
    assert (w, h) == (WIDTH, HEIGHT), (w, h)
    assert shot.stat().st_size > 50_000, "screenshot suspiciously small (blank window?)"


def test_error_pattern_catches_python_errors():
    """The log check itself: what it must catch, and Blender's ordinary output it must not."""
    caught = [
        "Traceback (most recent call last):",
        "ValueError: delta must be between 0 and 1",
        "bpy.types.Foo.RuntimeError: x",
        "Exception in module register(): /x/pcaseg_addon/__init__.py",
        "Error: Python: Traceback (most recent call last):",
        "Error: Operator failed",
    ]
    ignored = [
        "Info: Creature: body + 5 parts in 1.2 s",
        "Saved session recovery to '/tmp/quit.blend'",
        "Blender quit",
        "Read blend: /tmp/x.blend",
        "gui_session: results written: 5 part(s) besides the body",
        "Warning: something harmless",
    ]
    for line in caught:
        assert PYTHON_ERROR.search(line), line
    for line in ignored:
        assert not PYTHON_ERROR.search(line), line


def _run_session(cmd, env, gui_out, profile):
    """Run the GUI session; (exit code, log). Blender's own backtrace is added to the log."""
    log_path = gui_out / "blender.log"
    crash = profile / "tmp" / "blender.crash.txt"
    crash.unlink(missing_ok=True)
    t0 = time.time()
    with open(log_path, "w") as log:
        try:
            proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                  stdin=subprocess.DEVNULL, timeout=TIMEOUT, cwd=str(gui_out))
            rc = proc.returncode
        except subprocess.TimeoutExpired:
            rc = "timeout after %d s" % TIMEOUT
    log_text = log_path.read_text(encoding="utf-8", errors="replace")
    if crash.exists():  # the only clue to a crash on a CI machine
        log_text += "\n---- %s ----\n%s" % (crash, crash.read_text(encoding="utf-8", errors="replace"))
    print(log_text)
    print("GUI session: %.1f s, exit %s, output in %s" % (time.time() - t0, rc, gui_out))
    return rc, log_text
