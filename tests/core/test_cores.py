"""decompose(cores=N): the same result on one core and on two (worker processes forked for
the patch graph's Dijkstras, threads for the mirror test), a clean fall-back to one core,
and a cancel honoured while a worker runs. No timing here (bench.benchmark)."""

import os
import time

import numpy as np
import pytest

from bench.creatures import make_creature
from processes import children
from pcaseg_addon import parameters
from pcaseg_addon.core import Cancelled, cores, decompose, protrusion


@pytest.fixture
def small_patch_graph(monkeypatch):
    """A creature small enough for a test, run through the paths big meshes take: the patch
    graph (above FINE_MAX_FACES) and its Dijkstras in workers (MIN_NODES)."""
    monkeypatch.setattr(protrusion, "FINE_MAX_FACES", 2000)
    monkeypatch.setattr(protrusion, "PATCH_CELLS", 400)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    c = make_creature(n_limbs=4, seed=1, resolution=20)
    assert len(c.faces) > protrusion.FINE_MAX_FACES
    return c


def _same(a, b):
    assert np.array_equal(a.labels, b.labels)
    assert np.array_equal(a.leaves, b.leaves)
    assert np.array_equal(a.parent, b.parent)
    assert np.array_equal(a.protrusion, b.protrusion)  # bit for bit, not just close
    assert np.array_equal(a.projection, b.projection)


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_one_and_two_cores_give_the_same_result(small_patch_graph):
    c = small_patch_graph
    one = decompose(c.vertices, c.faces, cores=1)
    two = decompose(c.vertices, c.faces, cores=2)
    assert one.n_parts >= 3
    _same(one, two)
    assert one.parameters["cores"] == 1 and two.parameters["cores"] == 2


def test_without_fork_two_cores_run_on_one(small_patch_graph, monkeypatch):
    c = small_patch_graph
    one = decompose(c.vertices, c.faces, cores=1)
    monkeypatch.setattr(cores, "can_fork", lambda: False)
    _same(one, decompose(c.vertices, c.faces, cores=2))


def test_a_worker_that_cannot_start_falls_back_to_the_caller(small_patch_graph, monkeypatch):
    c = small_patch_graph
    one = decompose(c.vertices, c.faces, cores=1)

    def refuse(*args, **kwargs):
        raise OSError("no more processes")

    import concurrent.futures

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", refuse)
    _same(one, decompose(c.vertices, c.faces, cores=2))


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_cancel_while_a_worker_runs(small_patch_graph, monkeypatch):
    """The caller keeps reporting while it waits for a worker, and stops when told to."""
    c = small_patch_graph
    seen = []

    caller = os.getpid()

    def slow_voronoi(matrix_and_seed, *in_the_caller):
        if os.getpid() != caller:
            time.sleep(0.5)  # in the worker: the caller must keep reporting meanwhile
        return voronoi(matrix_and_seed, *in_the_caller)

    voronoi = protrusion._voronoi
    monkeypatch.setattr(protrusion, "_voronoi", slow_voronoi)

    def progress(fraction, stage):
        seen.append(stage)
        return not (stage == "protrusion" and seen.count("protrusion") > 5)

    with pytest.raises(Cancelled):
        decompose(c.vertices, c.faces, cores=2, progress=progress)


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def _creature_graph_and_base():
    """A four-limbed creature's dual graph and its first base patch."""
    from pcaseg_addon.core.dual_graph import build_dual_graph
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    c = make_creature(n_limbs=4, seed=2, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    area, centroid, _ = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    return graph, protrusion.first_base(area, centroid)


def test_base_patches_chosen_by_short_searches_have_the_rows_of_full_ones(monkeypatch):
    """With a core to spare a worker chooses the bases by Dijkstras that stop early and
    computes the last rows, the caller the first ones: the bases, rows and patches of one
    core."""
    graph, base = _creature_graph_and_base()
    one = protrusion._farthest_point_rows(graph.matrix, base, 24)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    seen = []
    two = protrusion._farthest_point_rows(graph.matrix, base, 24, seen.append, cores.Cores(2))
    for a, b in zip(one, two):
        assert np.array_equal(a, b)
    assert (np.diff(seen) >= 0).all() and seen[-1] == 1.0


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_the_scale_row_runs_in_the_rows_worker_after_them(monkeypatch):
    """The call given to run after the last rows (the scale row) runs in their worker, one
    after the other (one fork), and the caller takes more rows for it: the bases, rows and
    patches of one core, the call's own result."""
    graph, base = _creature_graph_and_base()
    one = protrusion._farthest_point_rows(graph.matrix, base, 24)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    forks = []
    forked = cores._forked
    monkeypatch.setattr(cores, "_forked", lambda calls, n: forks.append(n) or forked(calls, n))
    caller_rows = []
    farthest_first = protrusion._farthest_first
    monkeypatch.setattr(protrusion, "_farthest_first", lambda matrix, base, k, *args, **kw: (
        caller_rows.append(k) or farthest_first(matrix, base, k, *args, **kw)))
    then = (os.getpid, (), 0, 6.0)
    *two, later = protrusion._farthest_point_rows(graph.matrix, base, 24, None,
                                                   cores.Cores(2), then)
    pid = later.result()
    for a, b in zip(one[:3], two):
        assert np.array_equal(a, b)
    assert forks == [1]  # one worker for both calls
    assert pid != os.getpid()
    # ceil(24 * 1.14 / 2) = 14 rows without the call, 3 more for its 6 rows.
    assert caller_rows == [17]


def test_cores_defaults_to_the_machine_and_is_checked():
    assert parameters.resolve()["cores"] == parameters.machine_cores() >= 1
    with pytest.raises(parameters.ParameterError, match="Cores"):
        parameters.resolve(cores=0)


def _creature_for_cleanup():
    """A five-limbed creature's mesh, dual graph, centroids, oriented normals and true
    labels: the clean-up's inputs."""
    from pcaseg_addon.core.dual_graph import build_dual_graph, orient_normals
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    c = make_creature(n_limbs=5, seed=3, resolution=16)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    area, centroid, normal = face_geometry(mesh)
    graph = build_dual_graph(mesh, mesh.vertices, centroid)
    normal = orient_normals(graph, normal, centroid, area)
    return mesh, graph, centroid, normal, np.asarray(c.labels, np.int64)[:len(area)].copy()


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
@pytest.mark.parametrize("sees_everything", [False, True])
def test_parts_cleaned_side_by_side_match_the_parts_cleaned_in_turn(sees_everything,
                                                                    monkeypatch):
    """Each part's clean-up done alone in a worker is kept where no earlier part changed
    what it depended on, and done again in turn where one did (forced here by a part that
    depends on every face): either way the labels of cleaning the parts one by one."""
    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    assert labels.max() >= 3
    in_turn = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    if sees_everything:
        alone = boundary._clean_alone

        def depends_on_everything(args):
            changed, values, seen = alone(args)
            return changed, values, np.packbits(np.ones(len(args[0]), bool))

        monkeypatch.setattr(boundary, "_clean_alone", depends_on_everything)
    side_by_side = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal,
                                             cores=cores.Cores(2))
    assert np.array_equal(in_turn, side_by_side)
    assert not np.array_equal(in_turn, labels)  # the clean-up did move borders


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
@pytest.mark.parametrize("grouping", ["found", "one group", "pairs"])
def test_parts_cleaned_in_turn_in_one_worker_match_the_parts_cleaned_in_turn(grouping,
                                                                             monkeypatch):
    """Parts whose bands may reach each other's go to one worker, cleaned there in turn;
    each result is checked against the labels its group's earlier parts left there: the
    labels of cleaning the parts one by one, whatever the grouping."""
    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    n = int(labels.max())
    in_turn = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    if grouping == "one group":
        monkeypatch.setattr(boundary, "_near_groups", lambda *args: [list(range(1, n + 1))])
    elif grouping == "pairs":
        monkeypatch.setattr(boundary, "_near_groups", lambda *args: [
            [p for p in range(1, n + 1) if (p - 1) // 2 == g] for g in range((n + 1) // 2)])
    side_by_side = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal,
                                             cores=cores.Cores(2))
    assert np.array_equal(in_turn, side_by_side)


def test_a_worker_cleans_its_next_group_on_the_labels_it_left():
    """A worker process takes the clean-up's groups in turn: the next group starts from the
    borders the worker's earlier groups drew (nearer to the labels in turn), and says which
    labels it started from: what _clean_alone gives on those labels."""
    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    cost, length = boundary.edge_cut_costs(graph, mesh.vertices, centroid, normal)
    width = boundary.DEFAULT_BAND_WIDTH
    clean_up = next(boundary._clean_ups)
    try:
        faces, _, (first,) = boundary._clean_in_turn(
            (clean_up, labels, [1], graph, cost, length, width))
        assert len(faces) == 0  # the first group: the labelling's labels
        faces, values, (second,) = boundary._clean_in_turn(
            (clean_up, labels, [2], graph, cost, length, width))
    finally:
        boundary._in_this_process.pop(clean_up, None)
    after_first = labels.copy()
    after_first[first[0]] = first[1]
    assert len(first[0]) and np.array_equal(faces, np.flatnonzero(after_first != labels))
    assert np.array_equal(values, after_first[faces])
    for got, expected in zip(second, boundary._clean_alone(
            (after_first, 2, graph, cost, length, width))):
        assert np.array_equal(got, expected)


def test_one_core_runs_long_calls_in_a_worker_while_reporting(monkeypatch):
    """With one core a long call still goes to a worker (one at a time) when someone is
    listening, so that the caller keeps reporting; the answer is the caller's own."""
    if not cores.can_fork():
        pytest.skip("worker processes need fork (Linux)")
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    beats = []
    one = cores.Cores(1, heartbeat=lambda: beats.append(1))
    import time

    def slow_square(x):
        time.sleep(0.3)
        return x * x

    assert one.start(slow_square, 7, size=1).result() == 49
    assert len(beats) >= 3
    assert cores.Cores(1).start(slow_square, 3, size=1).result() == 9  # no listener: here


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_a_part_spoilt_by_an_earlier_one_is_known_before_its_worker_ends(monkeypatch):
    """boundary._spoilt says a part's clean-up done alone will not do only when
    _merge_alone would clean it again (a face it saw, or a neighbour, changed), and with
    every worker still busy the labels are those of cleaning the parts in turn."""
    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    cost, length = boundary.edge_cut_costs(graph, mesh.vertices, centroid, normal)
    rng = np.random.default_rng(0)
    width = boundary.DEFAULT_BAND_WIDTH
    verdicts = set()
    for part in range(1, int(labels.max()) + 1):
        _, _, seen_bits = boundary._clean_alone((labels, part, graph, cost, length, width))
        seen = np.unpackbits(seen_bits, count=len(labels)).view(bool)
        body = np.flatnonzero(labels == 0)
        for changed in (body[rng.integers(0, len(body), 3)], np.flatnonzero(seen)[:5]):
            later = labels.copy()
            later[changed] = int(labels.max()) + 1  # an earlier part took these faces
            spoilt = boundary._spoilt(later, labels, part, graph, length, width)
            assert not spoilt or boundary._changed_near(later, labels, seen, graph)
            verdicts.add(spoilt)
    assert verdicts == {True, False}
    in_turn = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    monkeypatch.setattr(cores._InWorker, "ready", lambda self: False)
    side_by_side = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal,
                                             cores=cores.Cores(2))
    assert np.array_equal(in_turn, side_by_side)


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_no_worker_is_left_after_a_decomposition(small_patch_graph, monkeypatch):
    """Every worker is collected before decompose returns: after a plain run, after one
    whose clean-up gives up a worker's result (a part spoilt by an earlier one) and after a
    cancel while a worker runs. (A pool left to itself orphaned a Blender 4.3 worker.)"""
    import multiprocessing

    c = small_patch_graph
    before = set(children())
    decompose(c.vertices, c.faces, cores=2)
    assert multiprocessing.active_children() == [] and set(children()) <= before
    monkeypatch.setattr(cores._InWorker, "ready", lambda self: False)
    decompose(c.vertices, c.faces, cores=2, depth=2)
    assert multiprocessing.active_children() == [] and set(children()) <= before

    seen = []

    def progress(fraction, stage):
        seen.append(stage)
        return not (stage == "protrusion" and seen.count("protrusion") > 3)

    with pytest.raises(Cancelled):
        decompose(c.vertices, c.faces, cores=2, progress=progress)
    assert multiprocessing.active_children() == [] and set(children()) <= before


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_a_given_up_worker_is_stopped_and_collected(monkeypatch):
    """A result given up while its worker still runs: the worker is terminated when the
    pool's other results are in, not left to finish on its own."""
    import multiprocessing
    import time

    monkeypatch.setattr(cores, "MIN_NODES", 0)
    jobs = cores.Cores(2).each(time.sleep, [30.0, 0.0], size=1)
    assert jobs[1].result() is None
    t0 = time.monotonic()
    cores.release(jobs)
    assert time.monotonic() - t0 < 10  # terminated, not waited for (no timing: a bound)
    assert multiprocessing.active_children() == []


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_the_clean_up_collects_the_workers_whose_results_it_gives_up(monkeypatch):
    """Parts spoilt by earlier ones are cleaned in the caller at once; their workers, still
    busy, are stopped and collected before clean_boundaries returns."""
    import multiprocessing
    import time

    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    in_turn = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal)
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    alone = boundary._clean_alone

    def slow(args):
        time.sleep(60)  # in the worker: the caller does not wait for it
        return alone(args)

    monkeypatch.setattr(boundary, "_clean_alone", slow)
    monkeypatch.setattr(boundary, "_spoilt", lambda *args, **kwargs: True)
    before = set(children())
    side_by_side = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal,
                                             cores=cores.Cores(2))
    assert np.array_equal(in_turn, side_by_side)
    assert multiprocessing.active_children() == [] and set(children()) <= before


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_the_tree_refines_a_generation_side_by_side_with_the_same_result(small_patch_graph,
                                                                        monkeypatch):
    from pcaseg_addon.core import part_tree

    c = small_patch_graph
    one = decompose(c.vertices, c.faces, cores=1, depth=3)
    batches = []
    each = part_tree._refine_each

    def counted(surface, leaves, nodes, *args):
        batches.append(len(nodes) >= 2 and surface.cores.worth(
            part_tree.PIPELINE_SEARCHES * int(np.isin(leaves, nodes).sum())))
        return each(surface, leaves, nodes, *args)

    monkeypatch.setattr(part_tree, "_refine_each", counted)
    two = decompose(c.vertices, c.faces, cores=2, depth=3)
    assert any(batches)  # some generation went to workers
    _same(one, two)
    assert np.array_equal(one.level, two.level)
    for a, b in zip(one.joints, two.joints):
        assert np.array_equal(a.centre, b.centre) and a.radius == b.radius
    assert not children()


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_a_narrower_band_tried_beside_gives_the_labels_of_the_retry_in_turn(monkeypatch):
    """A part cleaned in the caller with a core free tries the half width in a worker at
    once: taken when no band of the full width could be cut (forced here), given up when
    one could; the labels either way those of one core, and no worker left."""
    import multiprocessing

    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    cost, length = boundary.edge_cut_costs(graph, mesh.vertices, centroid, normal)
    full = boundary.DEFAULT_BAND_WIDTH
    distances, cut_band = boundary._band_distances, boundary._cut_band
    width = {}

    def noted(labels, part, graph, length, band_width, *args):
        width["now"] = band_width
        return distances(labels, part, graph, length, band_width, *args)

    def fails_when_full(*args, **kwargs):  # the width the band test runs at, in turn
        return width["now"] != full and cut_band(*args, **kwargs)

    taken = []
    result = cores._InWorker.result

    def counted(self):
        taken.append(1)
        return result(self)

    monkeypatch.setattr(boundary, "_band_distances", noted)
    monkeypatch.setattr(boundary, "NARROWER_BESIDE_FACES", 0)
    monkeypatch.setattr(cores._InWorker, "result", counted)
    before = set(children())
    parts = range(1, int(labels.max()) + 1)
    used = {}  # per mode, the parts whose worker's result was taken
    for failing in (False, True):
        monkeypatch.setattr(boundary, "_cut_band", fails_when_full if failing else cut_band)
        moved = 0
        used[failing] = 0
        for part in parts:
            in_turn, beside = labels.copy(), labels.copy()
            boundary.clean_part_border(in_turn, part, graph, cost, length, full)
            monkeypatch.setattr(cores, "MIN_NODES", 0)
            taken.clear()
            boundary.clean_part_border(beside, part, graph, cost, length, full,
                                       cores=cores.Cores(2))
            monkeypatch.setattr(cores, "MIN_NODES", 200_000)
            assert np.array_equal(in_turn, beside)
            used[failing] += len(taken)
            moved += not np.array_equal(in_turn, labels)
        assert moved >= 2  # borders did move
    assert used[True] == len(parts) and used[False] < len(parts)
    assert multiprocessing.active_children() == [] and set(children()) <= before


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def _started_calls(monkeypatch):
    """The functions Cores.start is given from now on (every call worth a worker)."""
    monkeypatch.setattr(cores, "MIN_NODES", 0)
    started = []
    start = cores.Cores.start

    def counted(self, fn, *args, **kwargs):
        started.append(fn)
        return start(self, fn, *args, **kwargs)

    monkeypatch.setattr(cores.Cores, "start", counted)
    return started


def test_one_core_searches_a_large_band_for_its_loop_in_a_worker(monkeypatch):
    """With one core and someone listening, a large band's loop search and a large part's
    band search run in a worker while the caller reports: the labels of the searches in
    the caller, no worker left."""
    import multiprocessing

    from pcaseg_addon.core import boundary

    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    here = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal)
    started = _started_calls(monkeypatch)
    before = set(children())
    beats = []
    aside = boundary.clean_boundaries(labels, graph, mesh.vertices, centroid, normal,
                                      cores=cores.Cores(1, heartbeat=lambda: beats.append(1)))
    assert np.array_equal(here, aside)
    assert boundary._shortest_loop in started
    assert any(getattr(fn, "func", None) is boundary.csgraph.dijkstra for fn in started)
    assert multiprocessing.active_children() == [] and set(children()) <= before


def test_two_cores_search_a_large_band_in_a_worker_while_the_caller_reports(monkeypatch):
    """With cores to spare, a part cleaned in the caller (a re-clean) still hands its long
    searches to a worker while it reports: the labels of the searches in the caller."""
    from pcaseg_addon.core import boundary

    if not cores.can_fork():
        pytest.skip("worker processes need fork (Linux)")
    mesh, graph, centroid, normal, labels = _creature_for_cleanup()
    cost = boundary.edge_cut_costs(graph, mesh.vertices, centroid, normal)
    here = labels.copy()
    boundary.clean_part_border(here, 1, graph, *cost, boundary.DEFAULT_BAND_WIDTH)
    started = _started_calls(monkeypatch)
    for two in (cores.Cores(2, heartbeat=lambda: None),
                boundary._idle(cores.Cores(2, heartbeat=lambda: None), [cores._Later(id, (), {})])):
        aside = labels.copy()
        boundary.clean_part_border(aside, 1, graph, *cost, boundary.DEFAULT_BAND_WIDTH,
                                   cores=two)
        assert np.array_equal(here, aside)
        assert boundary._shortest_loop in started
        started.clear()


HALF_WRITTEN = """
import os, struct, sys, time
import concurrent.futures, multiprocessing
sys.path.insert(0, {root!r})
from pcaseg_addon.core import cores

pool = concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))

def stopped_while_writing():  # a result's header for 1 MB, then 1 kB of it
    os.write(pool._result_queue._writer.fileno(), struct.pack("!i", 1 << 20) + b"x" * 1000)
    time.sleep(60)

future = pool.submit(stopped_while_writing)
time.sleep(0.5)
cores._Pool(pool, [future]).close()
"""


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_a_worker_stopped_while_writing_its_result_does_not_hang_the_exit(tmp_path):
    """A worker stopped in the middle of sending its result left the pool's thread waiting
    for the rest of it, and the interpreter hung at exit (seen twice, in scripts that
    decomposed with two cores): the process ends."""
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "half_written.py"
    script.write_text(HALF_WRITTEN.format(root=str(Path(__file__).resolve().parents[2])))
    done = subprocess.run([sys.executable, str(script)], timeout=60, capture_output=True)
    assert done.returncode == 0, done.stderr.decode()[-2000:]


@pytest.mark.skipif(not cores.can_fork(), reason="worker processes need fork (Linux)")
def test_the_second_grid_goes_aside_by_its_work(monkeypatch):
    """The patch graph's second grid costs about GRID_SEARCHES searches of the faces: it
    goes to a worker when that work reaches MIN_NODES though the faces alone do not
    (Hand1: 100k faces, 200k the threshold); the same patch graph either way."""
    from pcaseg_addon.core.dual_graph import build_dual_graph
    from pcaseg_addon.core.mesh import face_geometry, prepare_mesh

    c = make_creature(n_limbs=4, seed=1, resolution=20)
    mesh, _ = prepare_mesh(c.vertices, c.faces)
    area, centroid, _ = face_geometry(mesh)
    matrix = build_dual_graph(mesh, mesh.vertices, centroid).matrix
    m = matrix.shape[0]
    forked = []
    fork = cores._forked

    def counted(calls, workers):
        forked.extend(fn for fn, _, _ in calls)
        return fork(calls, workers)

    monkeypatch.setattr(cores, "_forked", counted)
    monkeypatch.setattr(cores, "MIN_NODES", m + 1)
    here = protrusion.patch_graph(matrix, area, centroid, 400, cores=cores.Cores(1))
    assert forked == []
    aside = protrusion.patch_graph(matrix, area, centroid, 400, cores=cores.Cores(2))
    assert forked == [protrusion._grid_cells]
    for name in ("area", "centroid", "seed"):
        assert np.array_equal(getattr(here, name), getattr(aside, name))
    for a, b in zip(here.cells, aside.cells):
        assert np.array_equal(a, b)
    for part in ("data", "indices", "indptr"):
        assert np.array_equal(getattr(here.matrix, part), getattr(aside.matrix, part))
