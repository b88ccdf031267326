"""Batch on a folder: every mesh file of it, in parallel worker processes.

    blender -b -P pcaseg_addon/batch.py -- --input MESHES/ --out-dir RESULTS/ \\
        [--jobs N] [--contact-sheet SHEET.png] [--csv SUMMARY.csv] [--plots DIR] [--force]
        [--armature] [--scheduler tcp://HOST:8786 | local]

Each mesh is decomposed by its own worker, a separate ``blender -b`` (or, under the
bpy module, a separate Python) running the one-file batch, so a crash or a bad mesh
stops only that mesh. Per mesh, RESULTS/ gets ``<name>.json`` (the report) and
``<name>.seg``, plus ``<name>.png`` (the preview) when a contact sheet is asked and
``<name>.blend`` (the mesh with its results and PCASeg's armature) with --armature;
``<name>`` is the file's stem, or stem-extension when two files share a stem. A mesh
whose outputs all exist, are newer than the mesh and were made with the same
parameter options is skipped (``--force`` redoes it), so a stopped run resumes
where it was. A failing mesh does not stop the others: its error goes in the CSV
summary and the exit code is 1. Progress (done / total, rate, time left) goes to
stderr.

Where the processes run is the back-end's business: here (LocalWorkers), or on the
workers of a Dask cluster with --scheduler (batch_dask.DaskWorkers). Both run the same
task (batch_task.run_mesh), which hands the files back as bytes; this module checks what
is done, writes the files into RESULTS/, the CSV and the contact sheet, for both.
"""

import concurrent.futures
import contextlib
import csv
import json
import os
import shutil
import signal
import sys
import threading
import time

from .. import contact_sheet, parameters
from ..parameters import machine_cores as available
from ..child_env import clean_environment
from . import batch_task, files, images

CSV_COLUMNS = ("mesh", "faces", "parts", "seconds", "explained_pc1", "explained_pc2",
               "explained_pc3", "error")
FOLDER_OPTIONS = ("out_dir", "jobs", "csv", "contact_sheet", "force", "scheduler")
WORK = ".pcaseg-work"  # in the output folder: the logs of the meshes that failed
PART_PREFIX = ".pcaseg-"  # an output being written: .pcaseg-<name>.part, renamed when whole

# The package this module belongs to: pcaseg_addon, or the installed extension's name.
PACKAGE = __name__.rsplit(".", 2)[0]

_BPY_WORKER = """\
import importlib, os, sys
sys.path.insert(0, sys.argv[1])
importlib.import_module(sys.argv[2]).register()
batch = importlib.import_module(sys.argv[2] + ".blender.batch")
code = batch.main(sys.argv[3:])
sys.stdout.flush()
sys.stderr.flush()
os._exit(code)  # bpy 4.2 can crash at interpreter exit (docs/testing.md)
"""


def add_options(parser):
    """The folder options, added to the batch command's parser."""
    g = parser.add_argument_group(
        "folder (with --input DIR)",
        "every mesh file of DIR that this Blender reads (--input's formats), one worker process each")
    g.add_argument("--out-dir", metavar="DIR", help="where each mesh's <name>.json, <name>.seg "
                   "(and <name>.png) go; created if missing (required with --input DIR)")
    g.add_argument("--jobs", "-j", type=int, metavar="N",
                   help=f"worker processes at a time (default: the number of cores, {available()})")
    g.add_argument("--csv", metavar="SUMMARY.csv", help="the summary: mesh, faces, parts, seconds, "
                   "explained variance of PC1..PC3, error (default: DIR/summary.csv)")
    g.add_argument("--contact-sheet", metavar="SHEET.png", help="render each mesh's preview "
                   "(<name>.png) and tile them all, named, into this PNG; with --input DIR, "
                   "--preview SHEET.png does the same")
    g.add_argument("--force", action="store_true", help="redo meshes already done")
    g.add_argument("--scheduler", metavar="ADDRESS", help="run the meshes on a Dask cluster: "
                   "tcp://HOST:8786 (a `dask scheduler`), or `local` for a Dask cluster of "
                   "--jobs worker processes here; needs Dask's distributed package in "
                   "Blender's Python (README: On a cluster)")


def file_mode_error(args):
    """Why folder options cannot go with a one-file run, or None."""
    given = [o for o in FOLDER_OPTIONS if getattr(args, o, None) not in (None, False)]
    if given:
        return (f"--{given[0].replace('_', '-')} is for a folder: give --input DIR "
                "(a folder of mesh files)")
    return None


def _without_cores(overrides):
    return {k: v for k, v in overrides.items() if k != "cores"}


class FolderError(Exception):
    """A problem with the folder options (exit code 2)."""


def mesh_files(folder):
    """{name: path} of the mesh files directly in folder, names unique (see module doc)."""
    readable = tuple(ext for ext in files.readable() if ext != ".blend")
    found = sorted(f for f in os.listdir(folder)
                   if f.lower().endswith(readable) and not f.startswith(".")
                   and os.path.isfile(os.path.join(folder, f)))
    stems = [os.path.splitext(f)[0] for f in found]
    names = {}
    for f, stem in zip(found, stems):
        name = stem if stems.count(stem) == 1 else f"{stem}-{os.path.splitext(f)[1][1:].lower()}"
        names[name] = os.path.join(folder, f)
    return names


def _check(args):
    if not args.out_dir:
        raise FolderError("--input DIR needs --out-dir DIR for the results")
    for option in ("output", "seg", "json"):
        if getattr(args, option):
            raise FolderError(f"--{option} names one file; with --input DIR every mesh's results "
                              "go to --out-dir")
    if args.object or args.blend:
        raise FolderError("--input DIR decomposes mesh files; --object and --blend are for a .blend")
    if args.preview and args.contact_sheet and args.preview != args.contact_sheet:
        raise FolderError("with --input DIR, --preview is the contact sheet: give one of "
                          "--preview and --contact-sheet")
    if args.jobs is not None and args.jobs < 1:
        raise FolderError(f"--jobs must be at least 1, got {args.jobs}")
    if args.scheduler and args.scheduler != "local":
        if "://" not in args.scheduler:
            raise FolderError(f"--scheduler {args.scheduler!r}: give the scheduler's address, "
                              "tcp://HOST:PORT, or local")
        if args.jobs is not None:
            raise FolderError("--jobs is the number of workers of --scheduler local; on a "
                              "cluster each worker's --nthreads sets how many meshes it runs")
    if args.scheduler:
        from . import batch_dask  # importing it imports no Dask

        if batch_dask.check():
            raise FolderError(batch_dask.check())
    # Every output folder is created as mkdir -p does (after the checks).
    folders = [(os.path.abspath(args.out_dir), f"--out-dir {args.out_dir!r}")]
    for option, path, ext in (("--contact-sheet", args.contact_sheet or args.preview, ".png"),
                              ("--csv", args.csv, ".csv")):
        if path:
            if not path.lower().endswith(ext):
                raise FolderError(f"{option} {path!r} must end in {ext}")
            folders.append((os.path.dirname(os.path.abspath(path)), f"{option} {path!r}"))
    if args.plots:
        folders.append((os.path.abspath(args.plots), f"--plots {args.plots!r}"))
    meshes = mesh_files(args.input)
    if not meshes:
        raise FolderError(f"--input {args.input!r}: no mesh files ({', '.join(files.readable())}) in it")
    for folder, what in folders:
        make_folder(folder, what)
    return meshes


def make_folder(folder, what, error=FolderError):
    """Create the folder and its parents, as mkdir -p does; `error` with one clear line
    (naming `what` needed it) when it cannot be."""
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise error(f"{what}: cannot create the folder {folder!r}: {exc.strerror or exc}") from None


class Plan:
    """The outputs of one mesh and how to put them in place."""

    def __init__(self, name, path, out_dir, sheet, plots, armature=False):
        self.name, self.path = name, path
        self.out = {"json": os.path.join(out_dir, name + ".json"),
                    "seg": os.path.join(out_dir, name + ".seg")}
        if armature:  # the armature lives in a .blend: the worker saves one
            self.out["blend"] = os.path.join(out_dir, name + ".blend")
        if sheet:
            self.out["preview"] = os.path.join(out_dir, name + ".png")
        if plots:
            for kind in batch_task.PLOTS:
                self.out[kind] = os.path.join(plots, f"{name}_{kind}.png")
        self.work = os.path.join(out_dir, WORK, name)
        self.error = None
        self.seconds = None
        self.skipped = False

    def is_done(self, overrides):
        """Every output there, newer than the mesh, made with the same parameter options."""
        try:
            newer = os.path.getmtime(self.path)
            if not all(os.path.getmtime(p) >= newer for p in self.out.values()):
                return False
            with open(self.out["json"], encoding="utf-8") as fh:
                done_with = json.load(fh).get("overrides") or {}
            # The labels do not depend on the cores a worker was given.
            return _without_cores(done_with) == _without_cores(overrides)
        except (OSError, ValueError):
            return False

    def wanted(self):
        """The outputs the task makes besides the report and the .seg."""
        return [k for k in self.out if k not in ("json", "seg")]

    def finish(self, result):
        """Take a task's result (batch_task.run_mesh): its files into place, or its log kept
        in OUT/.pcaseg-work/<name>/log.txt."""
        self.seconds, self.error = result["seconds"], result["error"]
        if not self.error:
            try:
                self.deliver(result["files"])
            except (OSError, KeyError) as exc:
                self.error = f"could not write the results: {exc}"
        if self.error and result.get("log"):
            os.makedirs(self.work, exist_ok=True)
            with open(os.path.join(self.work, "log.txt"), "w", encoding="utf-8") as fh:
                fh.write(f"# {os.path.basename(self.path)} on {result['host']}\n{result['log']}")

    def deliver(self, contents):
        """Each file written whole, then renamed into place (_being_written), the report
        last: it marks the mesh done."""
        for key in sorted(self.out, key=lambda k: k == "json"):
            tmp = _being_written(self.out[key])
            with open(tmp, "wb") as fh:
                fh.write(contents[key])
            os.replace(tmp, self.out[key])


def _being_written(path):
    """Where a file is written before it is renamed to path: a hidden name beside it, so no
    partial file ever has an output's name."""
    folder, name = os.path.split(path)
    return os.path.join(folder, f"{PART_PREFIX}{name}.part")


def worker_command():
    """The start of a worker's command line: a new Blender (or bpy-module Python)
    running the one-file batch of this very package."""
    import bpy

    package_dir = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    binary = bpy.app.binary_path
    if binary and os.path.basename(binary).lower().startswith("blender"):
        if "." not in PACKAGE:  # pcaseg_addon from a folder: its entry script
            return [binary, "-b", "--factory-startup", "--python-exit-code", "1",
                    "-P", os.path.join(package_dir, "batch.py"), "--"]
        return [binary, "-b", "-c", "pcaseg"]  # an installed extension (Blender 4.2+)
    return [sys.executable, "-c", _BPY_WORKER, os.path.dirname(package_dir), PACKAGE]


def child_environment(command):
    """A worker that is another Blender gets none of this one's OCIO or Python settings."""
    return clean_environment(keep_python=command[0] == sys.executable)


def failure(error):
    """A task result for a mesh that never got a process of its own."""
    return dict(files={}, error=error, seconds=0.0, log="", host=None)


class LocalWorkers:
    """The local back-end: --jobs processes at a time on this machine, each started by
    batch_task.run_mesh from a thread here (batch_dask.DaskWorkers is the other one)."""

    def __init__(self, jobs):
        self.jobs = jobs
        self.stop = threading.Event()
        self.pool = concurrent.futures.ThreadPoolExecutor(jobs, thread_name_prefix="pcaseg")

    def describe(self):
        return f"with {self.jobs} worker{'s' if self.jobs != 1 else ''}"

    def window(self):
        """How many meshes may be under way at once."""
        return self.jobs

    def submit(self, plan, command, options):
        return self.pool.submit(batch_task.run_mesh, command, os.path.basename(plan.path),
                                plan.path, options, plan.wanted(), self.stop,
                                env=child_environment(command))

    def wait(self, pending, timeout):
        return concurrent.futures.wait(pending, timeout, concurrent.futures.FIRST_COMPLETED)

    def outcome(self, future):
        try:
            return future.result()
        except Exception as exc:  # e.g. Blender could not be started: this mesh fails
            return failure(str(exc))

    def cancel(self, pending):
        self.stop.set()
        for future in pending:
            future.cancel()

    def close(self):
        self.pool.shutdown(wait=True)


def _duration(seconds):
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class Progress:
    """done / total, rate and time left, one line per finished mesh, on stderr."""

    def __init__(self, total, already, stream=None):
        self.total, self.done, self.started = total, already, time.perf_counter()
        self.first = already
        self.stream = stream or sys.stderr

    def line(self, plan):
        self.done += 1
        elapsed = time.perf_counter() - self.started
        rate = (self.done - self.first) / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else 0.0
        what = f"failed: {plan.error}" if plan.error else f"{plan.note} in {plan.seconds:.1f} s"
        eta = f", {_duration(left)} left" if self.done < self.total else ""
        print(f"[{self.done}/{self.total}] {plan.name}: {what}  "
              f"({rate * 60:.1f} meshes/min{eta})", file=self.stream, flush=True)


def _report(plan):
    try:
        with open(plan.out["json"], encoding="utf-8") as fh:
            return json.load(fh)["objects"][0]
    except (OSError, ValueError, KeyError, IndexError):
        return None


def summary_rows(plans):
    rows = []
    for plan in plans:
        entry = None if plan.error else _report(plan)
        if entry is None:
            rows.append(dict(mesh=os.path.basename(plan.path),
                             error=plan.error or "no report", faces="", parts="", seconds="",
                             explained_pc1="", explained_pc2="", explained_pc3=""))
            continue
        ev = list(entry.get("explained_variance_ratio", [])) + [None] * 3
        rows.append(dict(mesh=os.path.basename(plan.path), faces=entry["n_faces"],
                         parts=entry["n_parts"], seconds=f"{entry['seconds']:.3f}",
                         **{f"explained_pc{k + 1}": "" if ev[k] is None else f"{ev[k]:.4f}"
                            for k in range(3)},
                         error=""))
    return rows


def write_csv(path, rows):
    tmp = _being_written(path)
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def write_contact_sheet(path, plans, tile_width=340):
    tiles = []
    for plan in plans:
        entry = None if plan.error else _report(plan)
        preview = plan.out.get("preview")
        canvas = images.read_png(preview)[..., :3] if entry and preview and os.path.isfile(preview) else None
        parts = entry and entry["n_parts"]
        note = "failed" if entry is None else (
            f"{'no' if not parts else parts} part{'' if parts == 1 else 's'}, {entry['n_faces']} faces")
        tiles.append((os.path.basename(plan.path), canvas, note))
    images.save_png(contact_sheet.contact_sheet(tiles, tile_width=tile_width), os.path.abspath(path))


def run(args, meshes, stream=None):
    """Process the folder; returns the exit code (0, or 1 when a mesh failed)."""
    stream = stream or sys.stderr
    out_dir = os.path.abspath(args.out_dir)
    os.makedirs(out_dir, exist_ok=True)
    sheet_path = args.contact_sheet or args.preview
    plans = [Plan(name, path, out_dir, bool(sheet_path), args.plots, args.armature)
             for name, path in meshes.items()]
    overrides = parameters.given(args)
    todo = [p for p in plans if args.force or not p.is_done(overrides)]
    for plan in plans:
        plan.skipped = plan not in todo
    jobs = max(1, min(args.jobs or available(), len(todo) or 1))
    if args.scheduler and todo:
        from . import batch_dask  # only here: the local batch needs no Dask

        backend = batch_dask.DaskWorkers(args.scheduler, jobs, stream)
    else:
        backend = LocalWorkers(jobs)
    try:
        print(f"pcaseg: {len(plans)} meshes in {args.input}: {len(plans) - len(todo)} already done, "
              f"{len(todo)} to do {backend.describe()}", file=stream, flush=True)
        # No oversubscription: the cores are shared out between the workers (one each when
        # there are as many workers as cores), unless --cores says otherwise.
        worker_values = dict(overrides)
        worker_values.setdefault("cores", max(1, available() // jobs))
        code = _run_tasks(backend, worker_command(), parameters.to_argv(worker_values), todo,
                          Progress(len(plans), len(plans) - len(todo), stream))
    finally:
        backend.close()
    if code:
        print("pcaseg: stopped; run the same command again to resume", file=stream, flush=True)
        return code
    # Keep the logs of the meshes that failed now (OUT/.pcaseg-work/<name>/log.txt), nothing else.
    work = os.path.join(out_dir, WORK)
    failed_names = {p.name for p in plans if p.error}
    if os.path.isdir(work):
        for name in os.listdir(work):
            if name not in failed_names:
                shutil.rmtree(os.path.join(work, name), ignore_errors=True)
        if not os.listdir(work):
            os.rmdir(work)
    csv_path = args.csv or os.path.join(out_dir, "summary.csv")
    write_csv(csv_path, summary_rows(plans))
    print(f"wrote {csv_path}")
    if sheet_path:
        write_contact_sheet(sheet_path, plans)
        print(f"wrote {sheet_path}")
    failed = [p for p in plans if p.error]
    if failed:
        print(f"pcaseg: {len(failed)} of {len(plans)} meshes failed: "
              + ", ".join(os.path.basename(p.path) for p in failed)
              + f" (their logs: {os.path.join(work, '<name>', 'log.txt')})", file=stream, flush=True)
    return 1 if failed else 0


def _run_tasks(backend, command, options, todo, progress):
    """Every mesh of todo through the back-end, a window of them under way at a time, each
    result put in place as it comes; 0, or 130 when interrupted (Ctrl C)."""
    # Largest first: the long ones start early and the workers end together.
    queue = sorted(todo, key=lambda p: -os.path.getsize(p.path))
    pending = {}  # future -> plan
    with _interruptible():
        try:
            while queue or pending:
                room = backend.window() - len(pending)
                while queue and room > 0:
                    room -= 1
                    plan = queue.pop(0)
                    pending[backend.submit(plan, command, options)] = plan
                done, _ = backend.wait(list(pending), 0.5)
                for future in done:
                    plan = pending.pop(future)
                    plan.finish(backend.outcome(future))
                    entry = None if plan.error else _report(plan)
                    plan.note = f"{entry['n_parts']} parts" if entry else ""
                    progress.line(plan)
        except KeyboardInterrupt:
            backend.cancel(list(pending))
            return 130
    return 0


@contextlib.contextmanager
def _interruptible():
    """Ctrl C raises KeyboardInterrupt here even inside Blender, whose Python has no SIGINT
    handler of its own (Blender would just quit, leaving the workers running)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)


def main(args):
    """The batch command on a folder (batch.main hands over when --input is a folder)."""
    try:
        meshes = _check(args)
    except FolderError as exc:
        print(f"pcaseg: error: {exc} (see --help)", file=sys.stderr)
        return 2
    try:
        return run(args, meshes)
    except OSError as exc:
        print(f"pcaseg: error: {exc}", file=sys.stderr)
        return 1
