"""Meshes per minute of the folder batch on its three back-ends, and the overhead per task.

    .venv/bin/python -m bench.batch_backends [--models DIR] [--workers 2] [--out build/bench-batch]

Runs ``blender -b -P pcaseg_addon/batch.py -- --input DIR --out-dir ... --force`` three
times on the same folder (default: the 76 PSB development models, ../shared/data/psb/off):

- ``local``: --jobs N, worker processes started by the submitter (no Dask);
- ``dask-local``: --scheduler local --jobs N, a LocalCluster of N worker processes;
- ``dask-tcp``: --scheduler tcp://127.0.0.1:PORT, a `dask scheduler` and N `dask worker
  --nthreads 1` started here beforehand (bench/local_cluster.py).

For each: wall seconds of the whole command (Blender's start and, for dask-local, the
cluster's start included), meshes per minute, the mean seconds of a mesh's own Blender
process (from the progress lines), and the overhead per task: (N x wall - the processes'
seconds) / meshes, i.e. what a worker slot spends per mesh outside the mesh's process
(starting it is inside: Blender's own start-up is in the process's seconds). It checks
that the three give the same labels. Needs Debian's Blender (or $PCASEG_BLENDER) and Dask
in the Python that Blender runs (apt install python3-distributed). Timings on a shared
machine move with its load: run it when the machine is quiet, and compare the back-ends
within one run.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from bench.local_cluster import REPO, Cluster, batch_command

DEFAULT_MODELS = Path(os.environ.get("PCASEG_SHARED_DATA") or REPO.parent / "shared" / "data") / "psb" / "off"


def run_batch(blender, models, out, extra):
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    run = subprocess.run(batch_command(blender, "--input", models, "--out-dir", out, "--force",
                                       *extra), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode not in (0, 1):
        sys.exit(f"batch_backends: the batch failed ({run.returncode}):\n{run.stderr[-3000:]}")
    seconds = [float(s) for s in re.findall(r"^\[\d+/\d+\] \S+: .* in ([\d.]+) s", run.stderr, re.M)]
    failed = len(re.findall(r"^\[\d+/\d+\] \S+: failed", run.stderr, re.M))
    return wall, seconds, failed


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--models", type=Path, default=DEFAULT_MODELS)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=REPO / "build" / "bench-batch")
    p.add_argument("--dask-python", default="/usr/bin/python3",
                   help="the Python of the tcp cluster: the one Blender runs (Debian's: the system's)")
    p.add_argument("--only", choices=("local", "dask-local", "dask-tcp"), action="append")
    args = p.parse_args(argv)
    blender = os.environ.get("PCASEG_BLENDER") or shutil.which("blender")
    if not blender or not args.models.is_dir():
        sys.exit(f"batch_backends: needs blender on PATH and the models in {args.models}")
    n = len([f for f in os.listdir(args.models) if not f.startswith(".")])
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"{n} meshes from {args.models}, {args.workers} workers, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the start")
    results = {}
    for backend in args.only or ("local", "dask-local", "dask-tcp"):
        cluster = None
        try:
            if backend == "local":
                extra = ["--jobs", args.workers]
            elif backend == "dask-local":
                extra = ["--scheduler", "local", "--jobs", args.workers]
            else:
                cluster = Cluster(args.dask_python, args.out / "cluster")
                for k in range(args.workers):
                    cluster.add_worker(f"w{k}")
                cluster.wait_for_workers()
                extra = ["--scheduler", cluster.address]
            wall, seconds, failed = run_batch(blender, args.models, args.out / backend, extra)
        finally:
            if cluster is not None:
                cluster.close()
        results[backend] = wall, seconds
        overhead = (args.workers * wall - sum(seconds)) / max(1, len(seconds) + failed)
        print(f"{backend:>10}: {wall:6.1f} s, {60 * n / wall:5.1f} meshes/min, a mesh's process "
              f"{sum(seconds) / max(1, len(seconds)):.2f} s, overhead per task {overhead:.2f} s"
              f"{f', {failed} failed' if failed else ''}  (load {os.getloadavg()[0]:.1f})",
              flush=True)
    names = sorted(f for f in os.listdir(args.out / next(iter(results))) if f.endswith(".seg"))
    same = all((args.out / b / f).read_bytes() == (args.out / next(iter(results)) / f).read_bytes()
               for b in results for f in names)
    print(f"labels identical on every back-end: {'yes' if same else 'NO'} ({len(names)} meshes)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
