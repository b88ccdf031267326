"""A Dask cluster on this machine, as separate processes on 127.0.0.1: a `dask scheduler`
on a free port and `dask worker`s, each in its own process group (so a whole "machine"
can be killed with one SIGKILL), all stopped by close(). For tests/cluster and
bench/batch_backends.py; run it with a Python that has Dask (Debian's Blender: the system
python3 with python3-distributed).
"""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def batch_command(blender, *argv):
    """The batch command line of this repository's PCASeg in that Blender."""
    return [blender, "-b", "--factory-startup", "--python-exit-code", "1",
            "-P", str(REPO / "pcaseg_addon" / "batch.py"), "--", *map(str, argv)]


class Process:
    """A process in its own session (process group), output to a log file."""

    def __init__(self, argv, log, env=None):
        self.log = Path(log)
        self.fh = open(self.log, "wb")
        self.proc = subprocess.Popen(argv, stdout=self.fh, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True,
                                     env=dict(os.environ, **(env or {})))
        self.pid = self.proc.pid

    def text(self):
        return self.log.read_text(errors="replace")

    def alive(self):
        """True while it runs; an AssertionError with the end of its log once it has stopped."""
        if self.proc.poll() is None:
            return True
        raise AssertionError(f"{self.log.stem} stopped ({self.proc.returncode}): {self.text()[-2000:]}")

    def group(self):
        """(pid, command name) of every live process of its group."""
        found = []
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            name = stat[stat.index("(") + 1:stat.rindex(")")]
            fields = stat[stat.rindex(")") + 2:].split()
            if int(fields[2]) == self.pid and fields[0] != "Z":
                found.append((int(entry), name))
        return found

    def kill_group(self, sig=signal.SIGKILL):
        try:
            os.killpg(self.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, grace=10):
        if self.proc.poll() is None:
            self.kill_group(signal.SIGTERM)
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                pass
        self.kill_group(signal.SIGKILL)  # and whatever it left behind in its group
        try:
            self.proc.wait(grace)
        except subprocess.TimeoutExpired:
            pass
        self.fh.close()


def wait_for(what, condition, timeout, step=0.2):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(step)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Cluster:
    """`dask scheduler` on 127.0.0.1 (a free port) and workers started by add_worker."""

    def __init__(self, python, folder, scheduler_env=None):
        self.python, self.folder = python, Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.processes = []
        info = self.folder / "scheduler.json"
        self.scheduler = self._start(
            [python, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(info), "--idle-timeout", "900"],
            "scheduler.log", scheduler_env)
        wait_for("the scheduler", lambda: info.is_file() and info.stat().st_size, 60)
        self.address = wait_for("the scheduler's address",
                                lambda: json.loads(info.read_text()).get("address"), 10)
        assert self.address.startswith("tcp://127.0.0.1:"), self.address
        self.workers = {}

    def _start(self, argv, log, env=None):
        p = Process(argv, self.folder / log, env)
        self.processes.append(p)
        return p

    def add_worker(self, name, env=None, preload=None):
        argv = [self.python, "-m", "distributed.cli.dask_worker", self.address,
                "--name", name, "--nthreads", "1", "--no-dashboard", "--death-timeout", "60",
                "--local-directory", str(self.folder / f"{name}-space")]
        if preload:
            argv += ["--preload", str(preload)]
        self.workers[name] = self._start(argv, f"{name}.log", env)
        return self.workers[name]

    def wait_for_workers(self, timeout=90):
        for name, w in self.workers.items():
            wait_for(f"worker {name} to register", lambda w=w: w.alive() and "Registered to" in w.text(),
                     timeout)

    def close(self):
        for p in reversed(self.processes):
            p.stop()
