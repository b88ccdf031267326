"""The machine's other cores: long scipy calls run in worker processes while the caller
reports progress (and can be cancelled), or computes something else meanwhile.

scipy's csgraph (Dijkstra, in scipy 1.10, 1.17 and 1.18) holds the GIL: two threads of
it are no faster than one, and a thread that waits on it cannot report progress either.
So the patch graph's two Voronoi searches (numpy's gathers and ufunc.at hold the GIL
too), its scale row and the parts' border clean-ups (Cores.map, Cores.start) run in
workers. numpy's sorts, scipy's sparse products
and cKDTree do release the GIL, so the smoothing (beside the edge sort) and the mirror
test (beside the labelling) run on threads (Cores.beside), and one long sort or matrix
build runs on a thread while the caller reports (quietly).

Workers are forked from the caller (concurrent.futures' ProcessPoolExecutor with the
fork start method), so they inherit its arrays as they are: only the call's small
arguments go to the worker and its result comes back, and no interpreter is started
(inside Blender ``sys.executable`` is Blender itself). Without fork (Windows, macOS, where
forking a GUI application is unsafe), on small inputs or if a worker cannot be started,
every call runs in the caller: the same results on one core. With someone listening to
the progress, a long call the caller would only wait for still runs in a worker, on the
core the caller leaves meanwhile (with one core, one at a time).

Every worker is collected before the call that started it returns (also when the caller
cancels or fails, or leaves a result it no longer needs): a pool whose results have all
been taken or given up (`release()`) is shut down and its processes joined, those still
busy terminated. A pool left to itself (shutdown(wait=False)) outlived a Blender 4.3
batch run: a forked worker, orphaned, waited for work forever.
"""

import itertools
import os
import sys
import time
import warnings

import numpy as np

from ..parameters import machine_cores as available

# Seconds between progress reports while the caller waits for a worker.
HEARTBEAT = 0.05
# Seconds a worker whose results are all in may take to exit before it is terminated.
EXIT_SECONDS = 2.0
# Calls smaller than this (the nodes their searches visit, about: a call's `size`) run in
# the caller: forking a worker would cost more than the call. Measured, a call that does
# nothing started, waited for and collected: 29-31 ms (16-19 ms of the caller's CPU) in a
# process holding 370 MB (decompose at Hand1's 100k faces), 75-98 ms at 1.2 GB; a search
# of 200k nodes takes about 0.05 s.
MIN_NODES = 200_000

# Nearest-neighbour queries run in chunks of about this many seconds (the first of
# FIRST_CHUNK points), with a sign of life between them.
CHUNK_SECONDS = 0.05
FIRST_CHUNK = 256

# Row-wise numpy steps over millions of rows (a gather, a difference, a norm) run in
# slices of this many rows, with a sign of life between them: one such step over the
# 3M dual edges of a 2M-face mesh holds the GIL for up to a second.
SLICE_ROWS = 1 << 18

# The calls a forked worker finds in its copy of this module: id -> (function, args).
_CALLS = {}
_ids = itertools.count()


def can_fork():
    """Whether workers can be forked here: on Linux, and not from a daemonic process (a
    multiprocessing.Pool's worker, as bench.evaluate's), which may have no children. A
    daemon has multiprocessing imported; importing it here would alias __main__ as
    __mp_main__, which crashed Blender 3.4 on exit (see _forked)."""
    if not (sys.platform.startswith("linux") and hasattr(os, "fork")):
        return False
    multiprocessing = sys.modules.get("multiprocessing")
    return multiprocessing is None or not multiprocessing.current_process().daemon


def nearest_in_chunks(tree, points, workers=1, tick=None, **options):
    """cKDTree.query(points, workers=workers, **options) in chunks, tick() after each (the
    answers do not depend on the chunks). A point far inside a surface (a mirror image, an
    eye inside a head) is slow to look up, about as far from much of it: the chunks grow
    or shrink to take about CHUNK_SECONDS each."""
    if tick is None:
        return tree.query(points, workers=workers, **options)
    gap, index = [], []
    start, size = 0, FIRST_CHUNK
    while start < len(points) or not gap:
        t0 = time.perf_counter()
        d, j = tree.query(points[start:start + size], workers=workers, **options)
        seconds = time.perf_counter() - t0
        gap.append(d)
        index.append(j)
        start += size
        tick()
        size = int(min(max(size * CHUNK_SECONDS / max(seconds, 1e-6), 16), 4 * size, 1 << 20))
    return np.concatenate(gap), np.concatenate(index)


def no_tick():
    """The stand-in for "no progress callback": by_slices and quietly then make one call."""


def by_slices(tick, n, fn):
    """fn(rows) over consecutive slices of range(n), SLICE_ROWS long, tick() after each,
    gathered into one array: for a row-wise step (each output row depends on its input row
    alone, so the slices give the same bits as one call). The output is allocated once and
    filled slice by slice: the first touch of fresh memory (page faults) is much of such a
    step's time here, and it too then comes in pieces. Without a tick, one call."""
    if tick is None or tick is no_tick or n <= SLICE_ROWS:
        return fn(slice(0, n))
    first = fn(slice(0, SLICE_ROWS))
    out = np.empty((n,) + first.shape[1:], first.dtype)
    out[:SLICE_ROWS] = first
    del first
    tick()
    for at in range(SLICE_ROWS, n, SLICE_ROWS):
        out[at:at + SLICE_ROWS] = fn(slice(at, at + SLICE_ROWS))
        tick()
    return out


def take_rows(array, index):
    """array[index] for an index array over the first axis of a 2-d array, the same
    values: numpy's take() gathers whole rows, several times faster than fancy indexing
    (at 1M faces, mesh.face_geometry's three corner gathers took 36 ms a slice of 262k faces
    indexed, 14 ms taken; the whole slice 51-54 ms against 28-29 ms)."""
    return array.take(index, axis=0)


def flatnonzero(tick, mask, offset=0, lead=()):
    """np.r_[lead, np.flatnonzero(mask) + offset] (int64), the mask looked at in slices of
    SLICE_ROWS with tick() after each: counted first, then filled into one array. Without
    a tick, one call."""
    lead = np.asarray(lead, np.intp)
    if tick is None or tick is no_tick or len(mask) <= SLICE_ROWS:
        return np.r_[lead, np.flatnonzero(mask) + offset]
    starts = range(0, len(mask), SLICE_ROWS)
    counts = [np.count_nonzero(mask[at:at + SLICE_ROWS]) for at in starts]
    tick()
    out = np.empty(len(lead) + sum(counts), np.intp)
    out[:len(lead)] = lead
    filled = len(lead)
    for at, count in zip(starts, counts):
        hit = np.flatnonzero(mask[at:at + SLICE_ROWS])
        hit += at + offset
        out[filled:filled + count] = hit
        filled += count
        tick()
    return out


def quietly(tick, fn, *args, **kwargs):
    """fn(*args, **kwargs) on a thread while the caller calls tick() every HEARTBEAT
    seconds: for one long call that releases the GIL (a sort, building a sparse matrix,
    a k-d tree), which the caller cannot interrupt to report. Without a tick, in the caller."""
    if tick is None or tick is no_tick:
        return fn(*args, **kwargs)
    return _OnThread(fn, args, kwargs, tick).result()


def _run(call_id):
    fn, args, kwargs = _CALLS[call_id]
    return fn(*args, **kwargs)


class Cores:
    """`n` cores for one decomposition; `heartbeat()` is called every HEARTBEAT seconds
    while waiting for a worker (it raises to cancel; the worker is then stopped)."""

    def __init__(self, n=1, heartbeat=None):
        self.n = max(1, int(n))
        self.heartbeat = heartbeat
        self.parallel = self.n > 1 and can_fork()
        # A long single call (a Dijkstra over a million faces) that the caller would only
        # wait for runs in a worker when someone listens, so that the caller can report and
        # be cancelled meanwhile: with one core one at a time, with more on the core the
        # caller leaves while it waits (the 1.1M bunny's re-cleaned border on two cores was
        # silent for 0.26-0.70 s in its band's search).
        self.quiet = can_fork() and heartbeat is not None

    def worth(self, size):
        """Whether calls on a graph of `size` nodes go to workers."""
        return self.parallel and size >= MIN_NODES

    def aside(self, size):
        """Whether a call on a graph of `size` nodes whose result the caller waits for goes
        to a worker (with one core, started when its result is asked for) so that the
        caller can report meanwhile."""
        return self.quiet and size >= MIN_NODES

    def start(self, fn, *args, size=0, **kwargs):
        """fn(*args, **kwargs) in a worker when there are cores to spare and `size` (the
        graph's nodes) is worth it; `.result()` of what this returns waits for it."""
        if not self.worth(size):
            if self.aside(size):
                # One core: the call still runs in a worker, started only when its result
                # is asked for (so one core computes at a time), while the caller reports.
                return _Later(lambda: self._fork(fn, args, kwargs).result(), (), {})
            return _Later(fn, args, kwargs)
        return self._fork(fn, args, kwargs)

    def _fork(self, fn, args, kwargs):
        try:
            (future,) = _forked([(fn, args, kwargs)], 1)
        except (OSError, RuntimeError, ValueError):
            self.parallel = self.quiet = False  # no worker: in the caller from now on
            return _Later(fn, args, kwargs)
        return _InWorker(future, fn, args, kwargs, self.heartbeat)

    def in_turn(self, calls, size=0):
        """Handles, as from start(), of calls [(fn, args)] run one after another in one
        worker: the later ones need no fork of their own and never run beside the earlier
        ones (one core besides the caller's). Without a worker, each as start() runs it."""
        if not self.worth(size):
            return [self.start(fn, *args, size=size) for fn, args in calls]
        return self._pooled(calls, 1)

    def beside(self, fn, *args, **kwargs):
        """fn(*args, **kwargs) on a thread beside the caller when there are cores to spare
        (for numpy sorts, sparse products and cKDTree queries, which release the GIL);
        `.result()` waits for it, calling heartbeat() meanwhile. On one core, the call runs
        in the caller when its result is asked for."""
        if self.n < 2:
            return _Later(fn, args, kwargs)
        return _OnThread(fn, args, kwargs, self.heartbeat)

    def map(self, fn, arg_list, size=0):
        """[fn(a) for a in arg_list], on up to `n` workers at a time (one pool: a worker
        takes the next call as soon as it is free)."""
        jobs = self.each(fn, arg_list, size)
        try:
            return [job.result() for job in jobs]
        finally:
            release(jobs)

    def each(self, fn, arg_list, size=0):
        """map's calls, started: one handle per call, whose `.result()` waits for it and
        `.ready()` says whether it is done (in the caller: computed when asked for)."""
        arg_list = list(arg_list)
        if len(arg_list) < 2 or not self.worth(size):
            return [self.start(fn, a, size=size) for a in arg_list]
        return self._pooled([(fn, (a,)) for a in arg_list], min(self.n, len(arg_list)))

    def _pooled(self, calls, workers):
        """Handles of calls [(fn, args)] on one pool of `workers` forked workers; if none
        starts, each in the caller when its result is asked for (and from now on)."""
        try:
            futures = _forked([(fn, args, {}) for fn, args in calls], workers)
        except (OSError, RuntimeError, ValueError):
            self.parallel = False
            return [_Later(fn, args, {}) for fn, args in calls]
        return [_InWorker(f, fn, args, {}, self.heartbeat)
                for f, (fn, args) in zip(futures, calls)]


def release(jobs):
    """Give up the results of `jobs` (handles from Cores.start, .each, .beside) not yet
    taken: their workers are stopped and collected, now or when the pool's last result is
    taken. For a `finally:` after the jobs' results were (or were not) needed."""
    for job in jobs:
        job.release()


def _forked(calls, workers):
    """Submit calls [(fn, args, kwargs)] to a pool of `workers` processes forked from this
    one; their futures, sharing one _Pool (`.pool` of each) that collects the workers when
    every future's result was taken or given up. Raises OSError, RuntimeError or
    ValueError if no worker starts."""
    import concurrent.futures.process
    import multiprocessing

    # multiprocessing keeps __main__ as __mp_main__ for spawn's children; fork needs no
    # such copy, and Blender 3.4 frees a `blender -P script`'s __main__ after the
    # script: the copy left behind crashed Blender on exit.
    if sys.modules.get("__mp_main__") is sys.modules.get("__main__"):
        sys.modules.pop("__mp_main__", None)

    ids = [next(_ids) for _ in calls]
    _CALLS.update(zip(ids, calls))
    try:
        with warnings.catch_warnings():
            # Python 3.12+ warns when a process with threads forks: the worker only
            # runs numpy and scipy on what it inherited.
            warnings.simplefilter("ignore", DeprecationWarning)
            pool = concurrent.futures.ProcessPoolExecutor(
                workers, mp_context=multiprocessing.get_context("fork"))
            try:
                futures = [pool.submit(_run, i) for i in ids]  # the workers fork at the first
            except BaseException:
                _Pool(pool, []).close()
                raise
    finally:
        for i in ids:
            del _CALLS[i]
    owner = _Pool(pool, futures)
    for future in futures:
        future.pool = owner
    return futures


class _Pool:
    """One ProcessPoolExecutor and its futures: when each future's result was taken or given
    up (done_with), the pool is shut down and its workers joined (terminated if any is
    still busy, or does not exit within EXIT_SECONDS)."""

    def __init__(self, executor, futures):
        self.executor = executor
        self.futures = list(futures)
        self.left = len(self.futures)
        self.closed = False

    def done_with(self, future):
        self.left -= 1
        if self.left <= 0:
            self.close()

    def close(self):
        if self.closed:
            return
        self.closed = True
        executor = self.executor
        processes = list((getattr(executor, "_processes", None) or {}).values())
        manager = getattr(executor, "_executor_manager_thread", None)
        results = getattr(executor, "_result_queue", None)
        given_up = [future.cancel() or future.done() for future in self.futures]
        if not all(given_up):
            for process in processes:  # a result no one will take: stop its worker
                process.terminate()
        executor.shutdown(wait=False, cancel_futures=True)  # the idle workers exit
        deadline = time.monotonic() + EXIT_SECONDS
        for process in processes:
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join()
        if manager is not None:
            manager.join(EXIT_SECONDS)
        if manager is not None and manager.is_alive() and results is not None:
            # A worker stopped while it wrote its result leaves half a message in the pipe,
            # and the pool's thread waits for the rest forever (the interpreter then hangs
            # at exit, joining it). This process's end of the pipe closed, the workers' gone
            # with them, the thread reads the end of the pipe instead and exits.
            results._writer.close()
            manager.join(EXIT_SECONDS)


class _Later:
    """A call run in the caller when its result is asked for."""

    def __init__(self, fn, args, kwargs):
        self.fn, self.args, self.kwargs = fn, args, kwargs

    def result(self):
        return self.fn(*self.args, **self.kwargs)

    def ready(self):
        return False

    def release(self):
        pass


class _OnThread:
    """A call on a thread of its own; an exception it raises is raised by result()."""

    def __init__(self, fn, args, kwargs, heartbeat):
        import threading

        self.heartbeat = heartbeat
        self.out = None
        self.error = None
        self.thread = threading.Thread(target=self._run, args=(fn, args, kwargs),
                                       name="pcaseg-beside", daemon=True)
        self.thread.start()

    def _run(self, fn, args, kwargs):
        try:
            self.out = fn(*args, **kwargs)
        except BaseException as exc:  # handed to the caller by result()
            self.error = exc

    def result(self):
        while self.thread.is_alive():
            self.thread.join(HEARTBEAT)
            if self.thread.is_alive() and self.heartbeat is not None:
                self.heartbeat()
        if self.error is not None:
            raise self.error
        return self.out

    def release(self):
        pass  # a thread cannot be stopped; it ends with its call (daemon, never left over)


class _InWorker:
    """A call in a forked worker; its pool is collected when every call's result was taken
    (result) or given up (release); a cancel or failure while waiting stops the pool."""

    def __init__(self, future, fn, args, kwargs, heartbeat):
        self.future, self.heartbeat = future, heartbeat
        self.fallback = (fn, args, kwargs)
        self.taken = False

    def ready(self):
        return self.future.done()

    def release(self):
        if not self.taken:
            self.taken = True
            self.future.pool.done_with(self.future)

    def result(self):
        from concurrent.futures import TimeoutError as Waiting  # the builtin from 3.11 on
        from concurrent.futures.process import BrokenProcessPool

        if self.taken:
            raise RuntimeError("a worker's result is taken once")
        try:
            while True:
                try:
                    out = self.future.result(timeout=HEARTBEAT)
                    break
                except Waiting:
                    if self.heartbeat is not None:
                        self.heartbeat()
                except BrokenProcessPool:
                    # The worker died (killed, out of memory): the call runs here instead.
                    self.release()
                    fn, args, kwargs = self.fallback
                    return fn(*args, **kwargs)
        except BaseException:
            self.future.pool.close()  # cancelled or failed: no other result is wanted
            self.release()
            raise
        self.release()
        return out
