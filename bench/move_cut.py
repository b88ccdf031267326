"""Move Cut's live step at 100k faces, in real Blender (the bpy module): seconds per step.

    .venv/bin/python -m bench.move_cut [MESH] [--steps 40] [--part 1] [--json OUT.json]

MESH defaults to ../shared/data/paper/feline.off ($PCASEG_SHARED_DATA) (99,732 faces). It is
decomposed once (depth 1); then, as the Cut slider and the modal drag do, the rings of
the part are measured once (the press) and the border steps from -1 to +1 ring radii:
each step is edits.slide_cut, i.e. editing.cut_leaves (the core) plus edits.preview (the
part and leaf attributes, material indices, face sets; with the Parts display on, its
colours too), and at the end finish_cut writes every output. Prints the
median and worst step and the machine's load average. Numbers, not a test: the machine
is shared and noisy. The target (issue 17): a step within 0.2 s.
"""

import argparse
import json
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("PCASEG_SHARED_DATA") or ROOT.parent / "shared" / "data")
FELINE = SHARED_DATA / "paper" / "feline.off"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh", nargs="?", default=str(FELINE))
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--part", type=int, default=1)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    if not Path(args.mesh).is_file():
        parser.error(f"{args.mesh} is missing (set PCASEG_SHARED_DATA to the shared data folder)")

    import bpy

    import pcaseg_addon
    from bench.meshes import import_object
    from pcaseg_addon.blender import edits, run

    obj = import_object(args.mesh)
    pcaseg_addon.register()
    bpy.context.view_layer.objects.active = obj
    obj.pcaseg.depth = 1
    t0 = time.perf_counter()
    run.decompose_object(obj)
    decompose_s = time.perf_counter() - t0

    # The steps of the Cut slider and of the modal drag alike: edits.slide_cut; the first
    # is the press (the rings measured), the last is written to every output (finish_cut).
    node = args.part
    offsets = [-1.0 + 2.0 * i / (args.steps - 1) for i in range(args.steps)]
    timings = {}
    for shown in ("OFF", "PARTS"):  # the viewport's Parts colours follow the cut too
        obj.pcaseg.display = shown
        t0 = time.perf_counter()
        edits.slide_cut(obj, node, 0.0)
        press_s = time.perf_counter() - t0
        steps = []
        for offset in offsets:
            t0 = time.perf_counter()
            edits.slide_cut(obj, node, offset)
            steps.append(time.perf_counter() - t0)
        edits.slide_cut(obj, node, 0.5)
        t0 = time.perf_counter()
        assert edits.finish_cut(obj)
        timings[shown] = press_s, steps, time.perf_counter() - t0
        edits.slide_cut(obj, node, 0.0)  # back, for the next run
        edits.finish_cut(obj)

    out = dict(mesh=Path(args.mesh).name, faces=len(obj.data.polygons), steps=args.steps,
               blender=bpy.app.version_string, load_average=os.getloadavg(),
               decompose_s=round(decompose_s, 2))
    for shown, (press_s, steps, finish_s) in timings.items():
        key = "display_" + shown.lower()
        out[key + "_press_s"] = round(press_s, 3)
        out[key + "_step_median_s"] = round(statistics.median(steps), 4)
        out[key + "_step_max_s"] = round(max(steps), 4)
        out[key + "_finish_s"] = round(finish_s, 3)
    for key, value in out.items():
        print(f"{key:28s} {value}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
