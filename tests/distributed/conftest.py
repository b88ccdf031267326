"""A real Dask cluster on this machine for the --scheduler tests: a `dask scheduler` and
`dask worker`s as separate processes on 127.0.0.1, each in its own process group (so a
test can kill a whole "machine" with SIGKILL), always stopped at the end.

The scheduler and the workers run the Python that Debian's Blender runs (the system
python3, with Debian's python3-distributed: scripts/setup.sh installs it), so the
submitter, `blender -b -P pcaseg_addon/batch.py -- --scheduler tcp://...`, speaks to a
cluster of the same Dask version.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

SYSTEM_PYTHON = "/usr/bin/python3"
N_MESHES = 40
RUN_TIMEOUT = 600  # seconds for one batch run of the 40 meshes on a busy 2-core machine


def _dask_python():
    if not os.path.isfile(SYSTEM_PYTHON):
        return None
    ok = subprocess.run([SYSTEM_PYTHON, "-c", "import distributed"], capture_output=True)
    return SYSTEM_PYTHON if ok.returncode == 0 else None


@pytest.fixture(scope="session")
def dask_python():
    python = _dask_python()
    if python is None:
        pytest.skip("the system python3 has no Dask (apt install python3-distributed; "
                    "scripts/setup.sh does it)")
    return python


@pytest.fixture(scope="session")
def blender():
    import shutil

    path = os.environ.get("PCASEG_BLENDER") or shutil.which("blender")
    if not path:
        pytest.skip("no blender executable (apt install blender)")
    return path


def write_off(path, vertices, faces):
    with open(path, "w") as fh:
        fh.write(f"OFF\n{len(vertices)} {len(faces)} 0\n")
        np.savetxt(fh, vertices, fmt="%.6f")
        np.savetxt(fh, np.c_[np.full(len(faces), len(faces[0])), faces], fmt="%d")


@pytest.fixture(scope="session")
def meshes(tmp_path_factory):
    """40 small creatures (about 2,000 faces each, 3 to 6 limbs)."""
    from bench.creatures import make_creature

    folder = tmp_path_factory.mktemp("meshes")
    for i in range(N_MESHES):
        c = make_creature(3 + i % 4, seed=i, resolution=16)
        write_off(folder / f"creature{i:02d}.off", c.vertices, c.faces)
    return folder


def batch_command(blender, *argv):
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
            wait_for(f"worker {name} to register", lambda w=w: "Registered to" in w.text(), timeout)

    def close(self):
        for p in reversed(self.processes):
            p.stop()


@pytest.fixture
def cluster(dask_python, tmp_path):
    clusters = []

    def make(**kwargs):
        c = Cluster(dask_python, tmp_path / f"cluster{len(clusters)}", **kwargs)
        clusters.append(c)
        return c

    yield make
    for c in clusters:
        c.close()


@pytest.fixture(scope="session")
def reference(blender, meshes, tmp_path_factory):
    """The local folder batch's results for the 40 meshes (worker processes, no Dask)."""
    out = tmp_path_factory.mktemp("reference")
    run = subprocess.run(batch_command(blender, "--input", meshes, "--out-dir", out, "--jobs", 2),
                         capture_output=True, text=True, timeout=RUN_TIMEOUT)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return out
