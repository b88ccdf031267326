"""Seconds per core stage, peak memory and Blender-side overhead, at 10k to 1M faces.

    python -m bench.benchmark [--sizes 10k,100k,300k,1M] [--exact] [--repeat 3]
                              [--depth 2] [--no-blender] [--json OUT.json]

Every size runs in fresh subprocesses (one for the core, one with bpy for the Blender
side), so that peak memory is the peak of that size alone. Meshes are real meshes from
``../shared/data``; sizes above the largest real ones are 1-to-4 midpoint subdivisions
of real meshes (done here in numpy). The core is timed ``--repeat`` times and the fastest
run is shown (the machine is shared: take the best). Printed:

- per size: seconds of input preparation (``prepare``: checking, welding, face geometry
  and the other work decompose() does outside its named stages, i.e. wall time minus the
  stages) and of every stage of ``DecomposeResult.stage_seconds``, the total (wall time of
  decompose()), the peak resident memory of decompose() (VmHWM, reset just before it),
  the number of parts found;
- the growth exponent log(t2/t1) / log(m2/m1) between successive sizes and from the size
  nearest 100k to the one nearest 1M;
- with ``--exact``: the exact all-pairs protrusion sum (Eq. 4 over every face pair) next
  to the approximation, on the largest piece of the smoothed mesh as decompose() uses it:
  its seconds and the approximation's max relative error. Up to ``--exact-limit`` faces
  the full sum is computed; above, the exact sum at a sample of faces (random ones plus
  the approximation's minimum and maximum), with the full sum's seconds extrapolated;
- with ``--depth N`` (default 2): decompose(depth=N) on the same mesh, its seconds, the
  part tree's own, the nodes it made and the ratio to depth 1;
- Blender-side overhead (bpy from this interpreter, the add-on's own functions): reading
  the mesh out of Blender (``mesh_data.read_object`` and the faces array) and writing every
  output back (``run.write_result`` with all outputs), in Object Mode.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
# ../shared/data, or $PCASEG_SHARED_DATA (as for the tests).
DATA = Path(os.environ.get("PCASEG_SHARED_DATA") or REPO.parent / "shared" / "data")

# name -> (file under ../shared/data, number of 1-to-4 subdivisions)
SIZES = {
    "10k": ("psb/off/1.off", 0),  # PSB Human, 9,408 faces
    "100k": ("paper/Hand1.off", 0),  # scanned hand, 100,170 faces
    "200k": ("extra/dragon.ply", 0),  # Stanford dragon, 200,000 faces
    "300k": ("extra/stanford-bunny.obj", 1),  # 69,451 x 4 = 277,804 faces
    "1M": ("extra/stanford-bunny.obj", 2),  # 69,451 x 16 = 1,111,216 faces
}
DEFAULT_SIZES = "10k,100k,200k,300k,1M"
STAGES = ("prepare", "smoothing", "dual_graph", "protrusion", "pca", "labelling", "boolean",
          "boundary", "tree")
ALL_OUTPUTS = {"vertex_groups", "materials", "face_sets", "face_masks", "analysis", "plots"}


# --- meshes -------------------------------------------------------------------------------

def subdivide(vertices, faces):
    """1-to-4 midpoint subdivision of a triangle mesh: a new vertex at every edge's middle."""
    faces = np.asarray(faces, np.int64)
    n = len(vertices)
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    key = edges[:, 0] * n + edges[:, 1]
    unique_key, inverse = np.unique(key, return_inverse=True)
    lo, hi = unique_key // n, unique_key % n
    vertices = np.vstack([vertices, 0.5 * (vertices[lo] + vertices[hi])])
    mid = (n + inverse).reshape(-1, 3)  # midpoints of edges 01, 12, 20
    a, b, c = faces.T
    m01, m12, m20 = mid.T
    new = np.stack([np.stack([a, m01, m20], 1), np.stack([b, m12, m01], 1),
                    np.stack([c, m20, m12], 1), np.stack([m01, m12, m20], 1)], 1)
    return vertices, new.reshape(-1, 3)


def load_size(name):
    """(vertices, faces, description) of a benchmark size."""
    from bench.meshes import read_mesh

    if name not in SIZES:
        raise SystemExit(f"unknown size {name!r}; choose from {', '.join(SIZES)}")
    path, times = SIZES[name]
    vertices, faces = read_mesh(DATA / path)
    for _ in range(times):
        vertices, faces = subdivide(vertices, faces)
    label = Path(path).name + (f" x{4 ** times}" if times else "")
    return vertices, np.asarray(faces), label


# --- memory -------------------------------------------------------------------------------

def _status_kb(field):
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def reset_peak():
    """Reset the kernel's peak-RSS counter (VmHWM) of this process; False if it can't."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def peak_mb():
    kb = _status_kb("VmHWM")
    if kb is None:
        import resource

        kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / 1024


# --- workers (run in a subprocess each) ----------------------------------------------------

def core_worker(name, repeat, exact, exact_limit, samples, depth=1):
    from pcaseg_addon.core import decompose

    vertices, faces, label = load_size(name)
    out = dict(size=name, mesh=label, faces=len(faces))
    runs = []
    for i in range(repeat):
        resettable = reset_peak()
        base = _status_kb("VmRSS") or 0
        first = []  # seconds to the first progress report (what the UI shows first)

        def progress(fraction, stage):
            if not first:
                first.append(time.perf_counter() - t0)

        t0 = time.perf_counter()
        result = decompose(vertices, faces, progress=progress)
        wall = time.perf_counter() - t0
        stages = dict(result.stage_seconds)
        stages["prepare"] = max(wall - sum(stages.values()), 0.0)
        runs.append(dict(total=wall, stages=stages, parts=result.n_parts, first_progress=first[0],
                         peak_mb=peak_mb() if resettable or i == 0 else None,
                         base_mb=base / 1024))
        del result
    best = min(runs, key=lambda r: r["total"])
    out.update(best)
    out["peak_mb"] = max(r["peak_mb"] or 0 for r in runs)
    out["all_totals"] = [r["total"] for r in runs]
    if depth > 1:
        # The part tree on top: the same mesh decomposed to `depth` levels, best of the repeats.
        tree_runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            result = decompose(vertices, faces, depth=depth)
            tree_runs.append((time.perf_counter() - t0, result.stage_seconds["tree"],
                              len(result.parent)))
            del result
        total, tree, nodes = min(tree_runs)
        out["tree"] = dict(depth=depth, total=total, tree=tree, nodes=nodes,
                           ratio=total / best["total"])
    if exact:
        out["exact"] = exact_check(vertices, faces, exact_limit, samples)
    return out


def exact_check(vertices, faces, limit, samples):
    """The approximation against the exact all-pairs sum, as decompose() would compute it
    on the largest piece of the smoothed mesh."""
    import scipy.sparse.csgraph as csgraph

    from pcaseg_addon.core import protrusion
    from pcaseg_addon.core.dual_graph import build_dual_graph
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh
    from pcaseg_addon.core.smoothing import smooth_vertices

    mesh, _ = prepare_mesh(vertices, faces)
    smoothed = smooth_vertices(mesh, 0.5, 100)
    area, centroid, _ = face_geometry(mesh.with_vertices(smoothed))
    graph = build_dual_graph(mesh, smoothed, centroid)
    n, piece = graph.components()
    matrix = graph.matrix
    if n > 1:
        idx = np.flatnonzero(piece == np.argmax(np.bincount(piece, weights=area)))
        matrix = matrix[idx][:, idx].tocsr()
        area, centroid = area[idx], centroid[idx]
    m = matrix.shape[0]
    t0 = time.perf_counter()
    approx = protrusion.protrusion_mu(matrix, area, centroid)
    approx_s = time.perf_counter() - t0
    method = "dual graph" if m <= protrusion.FINE_MAX_FACES else "patch graph"
    t0 = time.perf_counter()
    if m <= limit:
        exact = protrusion.exact_mu(matrix, area)
        exact_s = time.perf_counter() - t0
        pick = np.arange(m)
        kind = "all faces"
    else:
        # The exact sum at sampled faces, with the approximation's extremes among them, so
        # that p = (mu - min) / (max - min) can be compared there too.
        rng = np.random.default_rng(0)
        pick = np.unique(np.r_[rng.choice(m, min(samples, m), replace=False),
                               np.argmin(approx), np.argmax(approx)])
        exact = np.concatenate([csgraph.dijkstra(matrix, directed=True, indices=c) @ area
                                for c in np.array_split(pick, max(1, len(pick) // 16))])
        exact_s = (time.perf_counter() - t0) * m / len(pick)
        kind = f"{len(pick)} sampled faces"
    mu = approx[pick]
    rel = np.abs(mu - exact) / exact
    p_exact = (exact - exact.min()) / max(np.ptp(exact), 1e-300)
    p_approx = (mu - mu.min()) / max(np.ptp(mu), 1e-300)
    dp = np.abs(p_approx - p_exact)
    return dict(faces=m, method=method, approx_s=approx_s, exact_s=exact_s,
                max_rel_err=float(rel.max()), mean_rel_err=float(rel.mean()),
                max_dp=float(dp.max()), mean_dp=float(dp.mean()), kind=kind,
                extrapolated=m > limit)


def blender_worker(name, repeat):
    import bpy

    import pcaseg_addon
    from pcaseg_addon import blender_registration
    from pcaseg_addon.blender import mesh_data, run
    from pcaseg_addon.core import decompose

    vertices, faces, label = load_size(name)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not blender_registration.is_registered():
        pcaseg_addon.register()
    mesh = bpy.data.meshes.new("Bench")
    m = len(faces)
    mesh.vertices.add(len(vertices))
    mesh.vertices.foreach_set("co", vertices.astype(np.float32).ravel())
    mesh.loops.add(3 * m)
    mesh.loops.foreach_set("vertex_index", faces.astype(np.int32).ravel())
    mesh.polygons.add(m)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * m, 3, dtype=np.int32))
    mesh.update()
    obj = bpy.data.objects.new("Bench", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    result = None
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        arrays = mesh_data.read_object(obj)
        faces_in = arrays.faces()
        t_read = time.perf_counter() - t0
        if result is None:
            result = decompose(arrays.vertices, faces_in)
        t0 = time.perf_counter()
        run.write_result(obj, result, arrays, set(ALL_OUTPUTS))
        t_write = time.perf_counter() - t0
        runs.append(dict(read=t_read, write=t_write, overhead=t_read + t_write))
    best = min(runs, key=lambda r: r["overhead"])
    return dict(size=name, mesh=label, faces=m, **best, parts=result.n_parts)


def _spawn(args, timeout=3600):
    cmd = [sys.executable, "-m", "bench.benchmark", *args]
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return dict(error=" | ".join(tail) or f"exit {proc.returncode}")
    return json.loads(lines[-1])


# --- report -------------------------------------------------------------------------------

def _fmt(x, width=7, digits=2):
    return f"{x:{width}.{digits}f}" if isinstance(x, (int, float)) else f"{'-':>{width}}"


def print_core(rows):
    head = ["size", "mesh", "faces"] + list(STAGES) + ["total", "peak MB", "parts"]
    short = dict(dual_graph="dual", protrusion="protr", labelling="label", boundary="bound",
                 smoothing="smooth", boolean="bool", prepare="prep")
    print("Core, seconds per stage (best of the repeats)")
    print(f"{'size':>5} {'mesh':<24} {'faces':>9} " + " ".join(f"{short.get(s, s):>6}" for s in STAGES)
          + f" {'total':>7} {'peak MB':>8} {'parts':>5} {'1st progress':>12}")
    del head
    for r in rows:
        if "error" in r:
            print(f"{r['size']:>5} error: {r['error']}")
            continue
        st = r["stages"]
        print(f"{r['size']:>5} {r['mesh']:<24} {r['faces']:>9,} "
              + " ".join(_fmt(st.get(s), 6) for s in STAGES)
              + f" {_fmt(r['total'])} {r['peak_mb']:>8.0f} {r['parts']:>5} {_fmt(r['first_progress'], 12)}")


def growth(rows):
    """(from, to, exponent) between successive sizes, and from ~100k to ~1M faces."""
    ok = [r for r in rows if "error" not in r]
    out = [(a["size"], b["size"], _exponent(a, b)) for a, b in zip(ok, ok[1:])]
    near = [min(ok, key=lambda r: abs(math.log(r["faces"] / t)), default=None) for t in (1e5, 1e6)]
    a, b = near
    if (a is not None and b is not None and abs(math.log(a["faces"] / 1e5)) < 0.4
            and abs(math.log(b["faces"] / 1e6)) < 0.4 and (a["size"], b["size"]) not in
            [(x, y) for x, y, _ in out]):
        out.append((a["size"], b["size"], _exponent(a, b)))
    return out


def _exponent(a, b):
    return math.log(b["total"] / a["total"]) / math.log(b["faces"] / a["faces"])


def print_report(core, blender, exact):
    print_core(core)
    print()
    ex = growth(core)
    if ex:
        print("Growth exponent of the core total, log(t2/t1) / log(m2/m1):")
        for a, b, e in ex:
            print(f"  {a:>5} -> {b:<5} {e:5.2f}")
        print()
    if exact:
        print("Protrusion: the approximation (default base patches) vs the exact all-pairs sum "
              "on the dual graph")
        print(f"{'size':>5} {'faces':>9} {'method':>11} {'approx s':>9} {'exact s':>10} "
              f"{'mu max err':>11} {'mean':>7} {'p max err':>10} {'mean':>7}  checked on")
        for r in core:
            e = r.get("exact")
            if not e:
                continue
            star = "*" if e["extrapolated"] else " "
            print(f"{r['size']:>5} {e['faces']:>9,} {e['method']:>11} {e['approx_s']:>9.2f} "
                  f"{e['exact_s']:>9.1f}{star} {e['max_rel_err']:>10.2%} {e['mean_rel_err']:>7.2%} "
                  f"{e['max_dp']:>10.2%} {e['mean_dp']:>7.2%}  {e['kind']}")
        print("  mu err: |mu - exact| / exact; p err: |p - p_exact| with p = (mu - min) / (max - min),"
              " what the pipeline uses")
        if any(r.get("exact", {}).get("extrapolated") for r in core):
            print("  * extrapolated from the sampled rows")
        print()
    trees = [r for r in core if r.get("tree")]
    if trees:
        print("The part tree: decompose(depth=N) against depth 1 (best of the repeats)")
        print(f"{'size':>5} {'faces':>9} {'depth':>5} {'depth 1 s':>9} {'depth N s':>9} "
              f"{'tree s':>7} {'nodes':>5} {'ratio':>6}")
        for r in trees:
            t = r["tree"]
            print(f"{r['size']:>5} {r['faces']:>9,} {t['depth']:>5} {_fmt(r['total'], 9)} "
                  f"{_fmt(t['total'], 9)} {_fmt(t['tree'])} {t['nodes']:>5} {t['ratio']:>6.2f}")
        print("  target: depth 2 at most 1.5 x depth 1 at 100k faces")
        print()
    if blender:
        print("Blender-side overhead (bpy, Object Mode): read mesh + write all outputs, seconds")
        print(f"{'size':>5} {'faces':>9} {'read':>7} {'write':>7} {'overhead':>9}")
        for r in blender:
            if "error" in r:
                print(f"{r['size']:>5} error: {r['error']}")
                continue
            print(f"{r['size']:>5} {r['faces']:>9,} {_fmt(r['read'])} {_fmt(r['write'])} {_fmt(r['overhead'], 9)}")
        print()
    print("Targets: 100k core <= 1.5 s, Blender overhead <= 0.5 s; 1M core <= 15 s, "
          "peak <= 3 GB; growth 100k -> 1M <= 1.15")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default=DEFAULT_SIZES, help=f"comma-separated, of {', '.join(SIZES)}")
    ap.add_argument("--repeat", type=int, default=3, help="core runs per size; the best is shown")
    ap.add_argument("--exact", action="store_true", help="compare with the exact all-pairs protrusion")
    ap.add_argument("--exact-limit", type=int, default=20000,
                    help="largest piece for the full exact sum; above it, sampled faces")
    ap.add_argument("--samples", type=int, default=48, help="sampled faces above --exact-limit")
    ap.add_argument("--depth", type=int, default=2,
                    help="also time the part tree to this depth (1: skip; default 2)")
    ap.add_argument("--no-blender", action="store_true", help="skip the Blender-side overhead")
    ap.add_argument("--json", help="also write the numbers to this file")
    ap.add_argument("--worker", choices=("core", "blender"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    sizes = [s.strip() for s in args.sizes.split(",") if s.strip()]
    for s in sizes:
        if s not in SIZES:
            ap.error(f"unknown size {s!r}; choose from {', '.join(SIZES)}")

    if args.worker == "core":
        print(json.dumps(core_worker(sizes[0], args.repeat, args.exact, args.exact_limit,
                                     args.samples, args.depth)))
        return 0
    if args.worker == "blender":
        print(json.dumps(blender_worker(sizes[0], min(args.repeat, 2))))
        return 0

    core, blender = [], []
    for s in sizes:
        extra = ["--exact", "--exact-limit", str(args.exact_limit), "--samples",
                 str(args.samples)] if args.exact else []
        row = _spawn(["--worker", "core", "--sizes", s, "--repeat", str(args.repeat),
                      "--depth", str(args.depth), *extra])
        row.setdefault("size", s)
        core.append(row)
        print(f"[{s}] core {row.get('total', float('nan')):.2f} s", file=sys.stderr, flush=True)
        if not args.no_blender:
            brow = _spawn(["--worker", "blender", "--sizes", s, "--repeat", str(args.repeat)])
            brow.setdefault("size", s)
            blender.append(brow)
            print(f"[{s}] blender {brow.get('overhead', float('nan')):.2f} s", file=sys.stderr,
                  flush=True)
    print_report(core, blender, args.exact)
    if args.json:
        Path(args.json).write_text(json.dumps(dict(core=core, blender=blender), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
