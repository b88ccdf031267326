"""Seconds on one core and on all cores, per stage, peak memory, the longest gap between
progress reports, the part tree, the armature and Blender-side overhead, at 100k to 2M faces.

    python -m bench.benchmark [--sizes 100k,300k,1M,2M] [--exact] [--repeat 3]
                              [--depth 2] [--no-blender] [--json OUT.json]

Every size runs in fresh subprocesses (one for the core, one with bpy for the Blender
side), so that peak memory is the peak of that size alone. Meshes are real meshes from
``../shared/data``; sizes above the largest real ones are 1-to-4 midpoint subdivisions
of real meshes (done here in numpy). The core is timed ``--repeat`` times and the fastest
run is shown (the machine is shared: take the best). Printed:

- per size, with one core and with all of them in the same run (their ratio is the figure
  that counts on a shared machine), the labels compared between the two: seconds of input preparation (``prepare``: checking, welding, face geometry
  and the other work decompose() does outside its named stages, i.e. wall time minus the
  stages) and of every stage of ``DecomposeResult.stage_seconds``, the total (wall time of
  decompose()), the peak resident memory of decompose() (VmHWM, reset just before it),
  the number of parts found, the longest time between two progress reports (the
  longest the Blender UI waits for a sign of life and a chance to cancel);
- the growth exponent log(t2/t1) / log(m2/m1) between successive sizes and from the size
  nearest 100k to the one nearest 1M;
- with ``--exact``: the exact all-pairs protrusion sum (Eq. 4 over every face pair) next
  to the approximation, on the largest piece of the smoothed mesh as decompose() uses it:
  its seconds and the approximation's max relative error. Up to ``--exact-limit`` faces
  the full sum is computed; above, the exact sum at a sample of faces (random ones plus
  the approximation's minimum and maximum), with the full sum's seconds extrapolated;
- with ``--depth N`` (default 2): decompose(depth=N) on the same mesh (one run per number
  of cores), its seconds, the part tree's own, the nodes it made, the ratio to depth 1, and
  the armature core.rig.build_rig makes from that tree;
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
    "2M": ("extra/ogre.obj", 2),  # 124,008 x 16 = 1,984,128 faces
}
DEFAULT_SIZES = "100k,300k,1M,2M"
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

# Frames of the progress machinery itself, skipped when naming where a report came from.
_PLUMBING = {"report", "beat", "tick", "result", "<lambda>", "quietly", "seen"}


def _reporter():
    """Where in the add-on a progress report came from: 'file:line function' of the first
    frames outside the progress plumbing (innermost first)."""
    frame, names = sys._getframe(2), []
    while frame is not None and len(names) < 2:
        code = frame.f_code
        if "pcaseg_addon" in code.co_filename and code.co_name not in _PLUMBING:
            names.append(f"{Path(code.co_filename).name}:{frame.f_lineno} {code.co_name}")
        frame = frame.f_back
    return " < ".join(names) or "?"


def _timed(vertices, faces, **kwargs):
    """(seconds, result, longest gap between progress reports, peak MB, where the longest
    gap began and ended) of one decompose()."""
    from pcaseg_addon.core import decompose

    resettable = reset_peak()
    # The last report's time and place, the longest gap so far and its two places.
    last = dict(time=0.0, at="start", gap=0.0, where=("start", "start"))

    def progress(fraction, stage):
        now = time.perf_counter()
        at = f"[{stage}] {_reporter()}"
        if now - last["time"] > last["gap"]:
            last.update(gap=now - last["time"], where=(last["at"], at))
        last.update(time=now, at=at)

    t0 = last["time"] = time.perf_counter()
    result = decompose(vertices, faces, progress=progress, **kwargs)
    wall = time.perf_counter() - t0
    if time.perf_counter() - last["time"] > last["gap"]:
        last.update(gap=time.perf_counter() - last["time"], where=(last["at"], "end"))
    return wall, result, last["gap"], peak_mb() if resettable else None, last["where"]


def core_worker(name, repeat, exact, exact_limit, samples, depth=1, cores=(1, 0)):
    """Per number of cores (0: all): the best of `repeat` decompose(depth=1) runs, the
    longest gap between progress reports over all of them, the peak, then the part tree
    (decompose(depth)) and the armature on it."""
    from pcaseg_addon.core.cores import available
    from pcaseg_addon.core.rig import build_rig

    vertices, faces, label = load_size(name)
    out = dict(size=name, mesh=label, faces=len(faces), runs={})
    labels = {}
    for n in cores:
        n = n or available()
        runs = []
        for _ in range(repeat):
            wall, result, gap, peak, where = _timed(vertices, faces, depth=1, cores=n)
            stages = dict(result.stage_seconds)
            stages["prepare"] = max(wall - sum(stages.values()), 0.0)
            runs.append(dict(total=wall, stages=stages, parts=result.n_parts, gap=gap,
                             peak_mb=peak, gap_where=where))
            labels.setdefault(n, []).append(result.labels)
            del result
        best = dict(min(runs, key=lambda r: r["total"]))
        longest = max(runs, key=lambda r: r["gap"])
        best["gap"], best["gap_where"] = longest["gap"], longest["gap_where"]
        best["peak_mb"] = max(r["peak_mb"] or 0 for r in runs)
        best["all_totals"] = [r["total"] for r in runs]
        if depth > 1:
            wall, result, gap, peak, where = _timed(vertices, faces, depth=depth, cores=n)
            labels[n].append(result.leaves)
            t0 = time.perf_counter()
            rig = build_rig(vertices, faces, result.leaves, result.parent, result.joints)
            best["tree"] = dict(depth=depth, total=wall, tree=result.stage_seconds["tree"],
                                nodes=len(result.parent), gap=gap, gap_where=where, peak_mb=peak,
                                armature=time.perf_counter() - t0, bones=len(rig.names))
            del result, rig
        out["runs"][n] = best
    first = labels[min(labels)]
    out["same_labels"] = all(len(v) == len(first) and all(np.array_equal(a, b) for a, b in zip(v, first))
                             for v in labels.values())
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


def _modes(row):
    """(one-core run, all-cores run, all-cores count) of a core row."""
    runs = {int(k): v for k, v in row["runs"].items()}
    return runs[min(runs)], runs[max(runs)], max(runs)


def print_core(rows):
    short = dict(dual_graph="dual", protrusion="protr", labelling="label", boundary="bound",
                 smoothing="smooth", boolean="bool", prepare="prep")
    ok = [r for r in rows if "error" not in r]
    n_all = _modes(ok[0])[2] if ok else 0
    print(f"Core, depth 1, best of the repeats: one core and all {n_all} side by side "
          "(ratio = one core / all cores)")
    print(f"{'size':>5} {'mesh':<24} {'faces':>9} {'1 core s':>8} {'all s':>7} {'ratio':>5} "
          f"{'peak MB 1/all':>13} {'longest gap s 1/all':>19} {'parts':>5} {'same labels':>11}")
    for r in rows:
        if "error" in r:
            print(f"{r['size']:>5} error: {r['error']}")
            continue
        one, every, _ = _modes(r)
        print(f"{r['size']:>5} {r['mesh']:<24} {r['faces']:>9,} {_fmt(one['total'], 8)} "
              f"{_fmt(every['total'])} {one['total'] / every['total']:>5.2f} "
              f"{one['peak_mb']:>6.0f}/{every['peak_mb']:<6.0f} "
              f"{one['gap']:>9.2f}/{every['gap']:<9.2f} {every['parts']:>5} "
              f"{'yes' if r['same_labels'] else 'NO':>11}")
    print()
    print("The longest gap between progress reports: from the report before it to the one after")
    for r in ok:
        for n, run in sorted(((int(k), v) for k, v in r["runs"].items())):
            before, after = run.get("gap_where", ("?", "?"))
            print(f"{r['size']:>5} {n} core{'s' if n > 1 else ' '} {run['gap']:5.2f} s  {before}\n"
                  f"{'':>20}-> {after}")
    print()
    print("Seconds per stage, one core and all cores of the same run, and their ratio (the "
          "stages that gain nothing from more cores: ratio near 1; prep: wall time outside "
          "the named stages)")
    print(f"{'size':>5} {'cores':>5} " + " ".join(f"{short.get(s, s):>6}" for s in STAGES[:-1])
          + f" {'total':>7}")
    for r in ok:
        one, every, n = _modes(r)
        for name, run in (("1", one), (str(n), every)):
            st = run["stages"]
            print(f"{r['size']:>5} {name:>5} " + " ".join(_fmt(st.get(s), 6) for s in STAGES[:-1])
                  + f" {_fmt(run['total'])}")
        print(f"{r['size']:>5} {'ratio':>5} "
              + " ".join(_fmt(_ratio(one["stages"].get(s), every["stages"].get(s)), 6)
                         for s in STAGES[:-1])
              + f" {_fmt(_ratio(one['total'], every['total']))}")


def _ratio(a, b):
    """a / b, or None when either is missing or b is too small to divide by."""
    return a / b if isinstance(a, (int, float)) and isinstance(b, (int, float)) and b > 0.005 else None


def growth(rows, mode=1):
    """(from, to, exponent) between successive sizes, and from ~100k to ~1M faces, of the
    one-core (mode 0) or all-cores (mode 1) totals."""
    ok = [dict(r, total=_modes(r)[mode]["total"]) for r in rows if "error" not in r]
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
    one, every = growth(core, 0), growth(core, 1)
    if one:
        print("Growth exponent of the core total, log(t2/t1) / log(m2/m1), one core / all cores:")
        for (a, b, e1), (_, _, e2) in zip(one, every):
            print(f"  {a:>5} -> {b:<5} {e1:5.2f} / {e2:5.2f}")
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
    trees = [r for r in core if "error" not in r and _modes(r)[1].get("tree")]
    if trees:
        t0 = _modes(trees[0])[1]["tree"]
        print(f"The part tree (decompose(depth={t0['depth']}), one run) and the armature on it "
              "(core.rig.build_rig), one core / all cores")
        print(f"{'size':>5} {'faces':>9} {'depth N s':>13} {'tree s':>11} {'nodes':>5} "
              f"{'x depth 1':>9} {'armature s':>11} {'bones':>5} {'peak MB':>11} "
              f"{'longest gap s':>13}")
        for r in trees:
            (o, a, _) = _modes(r)
            to, ta = o["tree"], a["tree"]
            print(f"{r['size']:>5} {r['faces']:>9,} {to['total']:>6.2f}/{ta['total']:<6.2f} "
                  f"{to['tree']:>5.2f}/{ta['tree']:<5.2f} {ta['nodes']:>5} "
                  f"{ta['total'] / a['total']:>9.2f} {to['armature']:>5.2f}/{ta['armature']:<5.2f} "
                  f"{ta['bones']:>5} {to['peak_mb']:>5.0f}/{ta['peak_mb']:<5.0f} "
                  f"{to['gap']:>6.2f}/{ta['gap']:<6.2f}")
        print(f"The longest gap at depth {t0['depth']}: from the report before it to the one after")
        for r in trees:
            for n, run in sorted(((int(k), v) for k, v in r["runs"].items())):
                before, after = run["tree"].get("gap_where", ("?", "?"))
                print(f"{r['size']:>5} {n} core{'s' if n > 1 else ' '} {run['tree']['gap']:5.2f} s  "
                      f"{before}\n{'':>20}-> {after}")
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
    print("Targets: 100k <= 0.9 s; 1M <= 10 s with all cores, <= 14 s with one, all cores >= 1.6x "
          "faster; longest gap <= 0.25 s; labels the same; Blender read + write at 1M <= 1.0 s")
    print(f"Load average (1, 5, 15 min) at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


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
        totals = " / ".join(f"{r['total']:.2f}" for r in row.get("runs", {}).values())
        print(f"[{s}] core {totals or row.get('error')} s, load {os.getloadavg()[0]:.2f}",
              file=sys.stderr, flush=True)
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
