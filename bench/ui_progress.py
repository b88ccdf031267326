"""How soon the Decompose button shows progress, in a real Blender window.

    xvfb-run -a -s "-screen 0 1600x900x24" blender --factory-startup \
        --python bench/ui_progress.py -- [MESH] [--json OUT.json]

Loads MESH (default: ../shared/data/paper/Hand1.off, 100k faces), presses Decompose the
way the button does (INVOKE_DEFAULT, worker thread and modal timer), and prints the
seconds from the press to the first status-bar progress, the longest gap between two
progress updates while the core runs, and the total. Numbers, not a test: the machine
is shared and noisy.
"""

import json
import sys
import time
from pathlib import Path

import bpy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pcaseg_addon  # noqa: E402
from bench.meshes import import_object  # noqa: E402
from pcaseg_addon.operators.decompose import PCASEG_OT_decompose  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
out_json = args[args.index("--json") + 1] if "--json" in args else None
mesh_path = next((a for a in args if not a.startswith("--") and a != out_json),
                 str(ROOT.parent / "shared" / "data" / "paper" / "Hand1.off"))
updates = []  # (seconds since the press, fraction)
state = {}

# Every progress update goes through _status (a plain method, so it can be wrapped).
_status = PCASEG_OT_decompose._status


def _timed_status(self, context):
    _status(self, context)
    updates.append((time.perf_counter() - state["t0"], self._job.fraction))


PCASEG_OT_decompose._status = _timed_status


def load():
    obj = import_object(mesh_path)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def press():
    win = bpy.context.window_manager.windows[0]
    area = max((a for a in win.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width)
    with bpy.context.temp_override(window=win, screen=win.screen, area=area):
        state["t0"] = time.perf_counter()
        bpy.ops.pcaseg.decompose("INVOKE_DEFAULT")
    bpy.app.timers.register(wait, first_interval=0.1)


def wait():
    obj = bpy.context.view_layer.objects.active
    if len(obj.pcaseg.parts) == 0 and time.perf_counter() - state["t0"] < 300:
        return 0.1
    total = time.perf_counter() - state["t0"]
    times = [t for t, _ in updates]
    gaps = [b - a for a, b in zip(times, times[1:])]
    report = dict(mesh=Path(mesh_path).name, faces=len(obj.data.polygons),
                  first_progress_seconds=round(times[0], 3) if times else None,
                  progress_updates=len(times),
                  longest_gap_seconds=round(max(gaps), 3) if gaps else None,
                  total_seconds=round(total, 2), parts=len(obj.pcaseg.parts) - 1)
    print("ui_progress:", json.dumps(report))
    if out_json:
        Path(out_json).write_text(json.dumps(report, indent=2))
    bpy.ops.wm.quit_blender()


def start():
    pcaseg_addon.register()
    load()
    bpy.app.timers.register(press, first_interval=1.0)


bpy.app.timers.register(start, first_interval=1.0)
