"""The folder batch on a Dask cluster: ``--scheduler tcp://HOST:8786`` or ``--scheduler local``.

The back-end for batch_folder.run next to its LocalWorkers: the same plans, resume check,
progress, CSV and contact sheet, only the processes run on Dask workers. Each mesh is one
task, batch_task.run_mesh, sent with the mesh file's bytes (the code of batch_task goes
along by value, so a worker needs Dask and Blender with PCASeg, not this package on its
Python path); it runs the mesh in its own ``blender -b`` on the worker and returns every
file as bytes, which batch_folder.Plan.deliver writes into OUT here.

Failures, by where they happen:

- Blender crashes or fails on the mesh: the task returns the failure; the mesh is marked
  failed (it would crash again anywhere).
- The task raises (Blender cannot be started on that worker, its disk is full): Dask runs
  it again, up to RETRIES more times, then the mesh is marked failed with the error.
- The worker dies under the task (the machine goes down, the process is killed): the
  scheduler gives the task to another worker; a task that was running on
  ``distributed.scheduler.allowed-failures`` + 1 dying workers (3 + 1 by default) is
  marked failed (KilledWorker) instead of being tried for ever.

Ctrl C cancels every task not yet finished and stops the Blender processes under way.

Only imported with --scheduler: nothing else needs Dask.
"""

import os
import sys
import uuid

from . import batch_folder, batch_task

RETRIES = 2  # more runs of a task that raised (not of one that returned a failure)
SEND_LIMIT = 32 * 2**20  # bytes: a bigger mesh goes to the workers by scatter, not in its task
CONNECT_TIMEOUT = "20s"


def install_hint():
    """How to get Dask into the Python that runs this Blender."""
    python = f"Python {sys.version.split()[0]} ({sys.executable})"
    if sys.base_prefix == "/usr" and os.path.isdir("/usr/lib/python3/dist-packages"):
        how = ("sudo apt install python3-distributed (a Blender from the distribution's "
               "packages runs the system Python)")
    else:
        how = f"\"{sys.executable}\" -m pip install dask distributed"
    return (f"--scheduler needs Dask's distributed package in the Python that runs Blender, "
            f"{python}, and it is not there: install it with {how}")


def check():
    """Why --scheduler cannot be used here, or None."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return install_hint()
    return None


def _use_this_python_for_workers():
    """--scheduler local starts its workers with multiprocessing's spawn, which runs
    sys.executable; inside Blender that is a python3.x found on PATH (pyenv's, say) that
    need not be the one whose library Blender runs. Take the one beside that library."""
    import multiprocessing

    own = os.path.join(sys.base_exec_prefix, "bin", "python%d.%d" % sys.version_info[:2])
    if sys.prefix == sys.base_prefix and os.path.isfile(own):
        multiprocessing.set_executable(own)


class DaskWorkers:
    """The Dask back-end (see the module doc); the interface of batch_folder.LocalWorkers."""

    def __init__(self, address, jobs, stream):
        import cloudpickle
        import distributed

        self.distributed = distributed
        cloudpickle.register_pickle_by_value(batch_task)
        self.cluster = None
        if address == "local":
            _use_this_python_for_workers()
            self.cluster = distributed.LocalCluster(
                n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address=None)
            address = self.cluster.scheduler_address
        try:
            self.client = distributed.Client(address, timeout=CONNECT_TIMEOUT)
        except OSError as exc:
            if self.cluster is not None:
                self.cluster.close()
            raise OSError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.address, self.local = address, self.cluster is not None
        self.stop = distributed.Event(f"pcaseg-stop-{uuid.uuid4().hex}", client=self.client)

    def describe(self):
        threads = self.client.nthreads()
        where = "a local Dask cluster" if self.local else f"Dask at {self.address}"
        text = (f"on {where}: {len(threads)} worker{'s' if len(threads) != 1 else ''}, "
                f"{sum(threads.values())} at a time")
        return text + ("; waiting for workers to join" if not threads else "")

    def window(self):
        """Twice the workers' threads: each has its next mesh at hand, and the meshes wait
        here, not in the scheduler's memory."""
        return max(2, 2 * sum(self.client.nthreads().values()))

    def submit(self, plan, command, options):
        with open(plan.path, "rb") as fh:
            mesh = fh.read()
        if len(mesh) > SEND_LIMIT:  # to one worker directly, fetched from there by the task
            mesh = self.client.scatter(mesh, hash=False)
        # A LocalCluster's workers are this machine: the same environment as the local
        # batch's; a remote worker's processes get that worker's own.
        env = batch_folder.child_environment(command) if self.local else None
        return self.client.submit(
            batch_task.run_mesh, command, os.path.basename(plan.path), mesh, options,
            plan.wanted(), self.stop, env=env, key=f"pcaseg-{plan.name}-{uuid.uuid4().hex}",
            retries=RETRIES, pure=False)

    def wait(self, pending, timeout):
        try:
            return self.distributed.wait(pending, timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return set(), set(pending)

    def outcome(self, future):
        try:
            return future.result()
        except self.distributed.KilledWorker as exc:
            return batch_folder.failure(
                f"killed every worker that ran it, {exc.allowed_failures + 1} of them (the "
                f"scheduler's distributed.scheduler.allowed-failures is {exc.allowed_failures})")
        except Exception as exc:
            return batch_folder.failure(f"{type(exc).__name__}: {exc} (on the Dask worker, "
                                        f"tried {RETRIES + 1} times)")

    def cancel(self, pending):
        try:
            self.stop.set()
            self.client.cancel(list(pending))
        except Exception:  # the scheduler is gone: nothing left to cancel there
            pass

    def close(self):
        try:
            self.client.close(timeout=10)
        finally:
            if self.cluster is not None:
                self.cluster.close(timeout=20)
