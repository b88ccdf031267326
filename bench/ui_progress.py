"""Decompose in a real Blender window against headless: time and how steadily progress shows.

    .venv/bin/python -m bench.ui_progress [MESH] [--iterations 100 4000] [--repeat 3]
        [--blender blender] [--without-status] [--json OUT.json]

MESH defaults to ../shared/data/paper/feline.off ($PCASEG_SHARED_DATA) (99,732 faces). For each iteration count,
Decompose runs in a Blender window under Xvfb, pressed the way the button does
(INVOKE_DEFAULT: worker thread, modal timer, status bar), then headless (`blender -b`, the
same Blender, execute without a thread); that --repeat times, alternating. Each press
waits for a settled viewport (no redraw for SETTLED seconds), as an artist's would. Printed per iteration count:
the median seconds in the window and headless and their ratio, the number of status-bar
changes, and the longest stretch without a visible change (from the press to the
finished summary). --without-status adds window runs whose status bar is never set, to
tell the status updates' cost from the window's own. Numbers, not a test: the machine
is shared and noisy.

The same file is the script both Blenders run (with --session window|headless).
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("PCASEG_SHARED_DATA") or ROOT.parent / "shared" / "data")
FELINE = SHARED_DATA / "paper" / "feline.off"
# Seconds without a viewport redraw before a press (an artist presses on a settled view).
SETTLED = 1.0


def _arguments(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh", nargs="?", default=str(FELINE))
    parser.add_argument("--iterations", type=int, nargs="+", default=[100, 4000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--blender", default=shutil.which("blender") or "blender")
    parser.add_argument("--json", help="write the numbers here too")
    parser.add_argument("--without-status", action="store_true",
                        help="also run in the window with the status bar never set (what the "
                             "status updates cost, apart from the window itself)")
    parser.add_argument("--session", choices=["window", "headless", "window-quiet"],
                        help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    return parser.parse_args(argv)


# --- inside Blender ------------------------------------------------------------------------

def _load(bpy, path):
    from bench.meshes import read_mesh

    vertices, faces = read_mesh(path)
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    mesh = bpy.data.meshes.new(Path(path).stem)
    mesh.from_pydata(vertices.tolist(), [], faces.tolist())
    obj = bpy.data.objects.new(mesh.name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def _headless_session(bpy, args):
    import pcaseg_addon

    pcaseg_addon.register()
    obj = _load(bpy, args.mesh)
    runs = []
    for iterations in args.iterations:
        for _ in range(args.repeat):
            obj.pcaseg.iterations = iterations
            t0 = time.perf_counter()
            assert bpy.ops.pcaseg.decompose() == {"FINISHED"}
            runs.append(dict(iterations=iterations, seconds=time.perf_counter() - t0))
            bpy.ops.pcaseg.clear()
    Path(args.out).write_text(json.dumps(runs))


def _window_session(bpy, args):
    import pcaseg_addon
    from pcaseg_addon.operators.decompose import PCASEG_OT_decompose

    todo = [it for it in args.iterations for _ in range(args.repeat)]
    runs, state = [], {"sets": []}

    # Every status-bar change, with its time: what the artist sees move.
    status_text_set = bpy.types.WorkSpace.status_text_set

    def timed_status_text_set(self, text):
        state["sets"].append((time.perf_counter(), text))
        if args.session != "window-quiet":
            return status_text_set(self, text)

    bpy.types.WorkSpace.status_text_set = timed_status_text_set
    finish = PCASEG_OT_decompose._finish

    def timed_finish(self, job, skipped, context):
        out = finish(self, job, skipped, context)
        state["done"] = time.perf_counter()
        return out

    PCASEG_OT_decompose._finish = timed_finish

    # The press waits for a settled viewport: after a Clear, the 3D view redraws the mesh
    # a few times (about 0.45 s each with software OpenGL), which would otherwise be
    # counted against the next run.
    def drawn():
        state["drawn"] = time.perf_counter()

    bpy.types.SpaceView3D.draw_handler_add(drawn, (), "WINDOW", "POST_PIXEL")
    state["drawn"] = time.perf_counter()

    def override():
        win = bpy.context.window_manager.windows[0]
        area = max((a for a in win.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width)
        return bpy.context.temp_override(window=win, screen=win.screen, area=area)

    def press():
        if time.perf_counter() - state["drawn"] < SETTLED:
            return 0.1
        obj = bpy.context.view_layer.objects.active
        obj.pcaseg.iterations = todo[len(runs)]
        state.update(sets=[], done=None)
        with override():
            state["t0"] = time.perf_counter()
            bpy.ops.pcaseg.decompose("INVOKE_DEFAULT")
        bpy.app.timers.register(wait, first_interval=0.05)
        return None

    def wait():
        if state["done"] is None:
            if time.perf_counter() - state["t0"] > 600:
                bpy.ops.wm.quit_blender()
            return 0.05
        t0, done = state["t0"], state["done"]
        # The visible changes while it runs: the press, each new text, the summary.
        shown = [(t0, "press")] + [(t, text) for t, text in state["sets"] if text and t <= done]
        shown.append((done, "finished"))
        gaps = [(b[0] - a[0], a[1], b[1]) for a, b in zip(shown, shown[1:])]
        longest = max(gaps)
        runs.append(dict(iterations=todo[len(runs)], seconds=done - t0,
                         status_changes=len(shown) - 2, longest_stretch=longest[0],
                         longest_between=longest[1:]))
        with override():
            bpy.ops.pcaseg.clear()
        if len(runs) < len(todo):
            bpy.app.timers.register(press, first_interval=1.0)
        else:
            Path(args.out).write_text(json.dumps(runs))
            bpy.ops.wm.quit_blender()
        return None

    def start():
        pcaseg_addon.register()
        _load(bpy, args.mesh)
        bpy.app.timers.register(press, first_interval=1.0)

    bpy.app.timers.register(start, first_interval=1.0)


# --- the driver ------------------------------------------------------------------------------

def _run_blender(args, session, out):
    script = [str(Path(__file__).resolve()), "--", args.mesh, "--session", session,
              "--out", str(out), "--repeat", "1",
              "--iterations", *map(str, args.iterations)]
    blender = [args.blender, "--factory-startup", "-noaudio", "--python-exit-code", "1"]
    if session == "headless":
        cmd = blender[:1] + ["-b"] + blender[1:] + ["--python", *script]
    else:
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1600x900x24", *blender,
               "--window-geometry", "0", "0", "1600", "900", "--python", *script]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, timeout=3600)
    return json.loads(out.read_text())


def main(argv=None):
    args = _arguments(argv)
    if not Path(args.mesh).exists():
        sys.exit(f"ui_progress: no mesh {args.mesh} (the shared data is absent)")
    window, headless, quiet = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):  # alternated, so that the machine's load hits both alike
            window += _run_blender(args, "window", Path(tmp) / "window.json")
            headless += _run_blender(args, "headless", Path(tmp) / "headless.json")
            if args.without_status:
                quiet += _run_blender(args, "window-quiet", Path(tmp) / "quiet.json")
    rows = []
    for iterations in args.iterations:
        w = [r for r in window if r["iterations"] == iterations]
        h = [r["seconds"] for r in headless if r["iterations"] == iterations]
        row = dict(iterations=iterations,
                   window_seconds=[round(r["seconds"], 2) for r in w],
                   headless_seconds=[round(s, 2) for s in h],
                   ratio=round(statistics.median(r["seconds"] for r in w) / statistics.median(h), 3),
                   status_changes=[r["status_changes"] for r in w],
                   longest_stretch=[round(r["longest_stretch"], 2) for r in w],
                   longest_between=[r["longest_between"] for r in w])
        q = [r["seconds"] for r in quiet if r["iterations"] == iterations]
        if q:
            row["window_without_status_seconds"] = [round(x, 2) for x in q]
            row["ratio_without_status"] = round(statistics.median(q) / statistics.median(h), 3)
        rows.append(row)
        print(f"{Path(args.mesh).name} iterations={iterations}: window {row['window_seconds']} s, "
              f"headless {row['headless_seconds']} s, median ratio {row['ratio']}; "
              f"{row['status_changes']} status changes, longest stretch without a visible "
              f"change {row['longest_stretch']} s, between {row['longest_between']}")
        if q:
            print(f"    without status updates: window {row['window_without_status_seconds']} s, "
                  f"median ratio {row['ratio_without_status']}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    if "--session" in sys.argv:  # inside Blender
        import bpy

        _args = _arguments(sys.argv[sys.argv.index("--") + 1:])
        sys.path.insert(0, str(ROOT))
        (_headless_session if _args.session == "headless" else _window_session)(bpy, _args)
    else:
        main()
