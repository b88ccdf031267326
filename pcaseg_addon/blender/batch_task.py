"""One mesh of a folder batch, as its own Blender process: the task that every back-end runs.

The local back-end calls :func:`run_mesh` in a thread per worker; the Dask back-end
(batch_dask.py) sends it to a Dask worker, perhaps on another machine. Either way it
runs the one-file batch in a new ``blender -b`` (or bpy-module Python) in a throw-away
folder and hands back every file it wrote as bytes, so the machine that asked for the
mesh writes them into the output folder itself (batch_folder.Plan.deliver) and the one
that ran it needs no shared file system. Standard library only: no bpy, no Dask (the
Dask back-end sends this module's code along with each task, so a worker needs Dask and
Blender with PCASeg, not this package on its Python path).

A crash of Blender (a signal, a non-zero exit) is a failed mesh, returned like any other
result: running it again would crash again. An exception raised here (Blender cannot be
started on this machine, the disk is full) is left to the caller, which may try the
mesh elsewhere.
"""

import os
import shlex
import shutil
import signal
import socket
import subprocess
import tempfile
import time

# On a worker: the command that starts the one-file batch there, up to the batch options,
# e.g. "/opt/blender-4.2/blender -b -c pcaseg"; default: the submitting machine's command.
WORKER_COMMAND_ENV = "PCASEG_WORKER_COMMAND"
RESULT_NAMES = {"json": "result.json", "seg": "result.seg", "preview": "result.png",
                "blend": "result.blend"}
PLOTS = ("pca", "protrusion")


def worker_command(submitted):
    """The command that runs the one-file batch on this machine: $PCASEG_WORKER_COMMAND, else
    the submitter's own, which must then exist here too."""
    own = os.environ.get(WORKER_COMMAND_ENV)
    if own:
        return shlex.split(own)
    missing = [a for a in submitted[:1] + [a for a in submitted if a.endswith(".py")]
               if os.path.isabs(a) and not os.path.exists(a)]
    if missing:
        raise FileNotFoundError(
            f"{missing[0]} does not exist on {socket.gethostname()}: set {WORKER_COMMAND_ENV} "
            "in the worker's environment to the command that runs PCASeg's batch there, "
            "e.g. \"blender -b -c pcaseg\" (Blender 4.2+ with the extension enabled) or "
            "\"blender -b --factory-startup -P /path/to/pcaseg_addon/batch.py --\"")
    return list(submitted)


def run_mesh(command, file_name, mesh, options, wanted, stop=None, poll=1.0, env=None):
    """Decompose one mesh file in a new process; returns what it made.

    command: the worker command (see worker_command); file_name: the mesh file's name
    (its extension picks the reader, its stem names the object); mesh: the file's bytes,
    or the path of a file this machine can read; options: the parameter options
    (["--iterations", "60", ...]); wanted: the outputs besides "json" and "seg" ("preview",
    "pca", "protrusion", "blend": the .blend with PCASeg's armature); stop: an object with is_set() (threading.Event, distributed.Event)
    that ends the process early, looked at every poll seconds; env: the process's
    environment (default: this one's).

    Returns a dict: files {output: bytes} (all of json, seg and wanted, or empty when it
    failed), error (None or one line), seconds (the process's run time), log (its output,
    when it failed), host (where it ran).
    """
    command = worker_command(command)
    work = tempfile.mkdtemp(prefix="pcaseg-task-")
    try:
        if isinstance(mesh, (bytes, bytearray, memoryview)):
            path = os.path.join(work, os.path.basename(file_name))
            with open(path, "wb") as fh:
                fh.write(mesh)
        else:
            path = mesh
        argv = ["--input", path, "--json", os.path.join(work, RESULT_NAMES["json"]),
                "--seg", os.path.join(work, RESULT_NAMES["seg"])]
        if "preview" in wanted:
            argv += ["--preview", os.path.join(work, RESULT_NAMES["preview"])]
        if "blend" in wanted:  # the mesh with its armature
            argv += ["--armature", "--output", os.path.join(work, RESULT_NAMES["blend"])]
        plots = os.path.join(work, "plots")
        if any(k in wanted for k in PLOTS):
            os.mkdir(plots)
            argv += ["--plots", plots]
        log_path = os.path.join(work, "log.txt")
        start = time.perf_counter()
        with open(log_path, "wb") as log:
            proc = subprocess.Popen(command + argv + list(options), stdout=log,
                                    stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    env=env)
            try:
                while True:
                    try:
                        proc.wait(timeout=poll)
                        break
                    except subprocess.TimeoutExpired:
                        pass
                    if stop is not None and stop.is_set():
                        proc.terminate()
                        try:
                            proc.wait(timeout=10)
                        except subprocess.TimeoutExpired:
                            proc.kill()
                            proc.wait()
                        break
            except BaseException:
                proc.kill()
                proc.wait()
                raise
        seconds = time.perf_counter() - start
        with open(log_path, encoding="utf-8", errors="replace") as fh:
            log_text = fh.read()
        result = dict(files={}, error=None, seconds=seconds, log=log_text,
                      host=socket.gethostname())
        stem = os.path.splitext(os.path.basename(file_name))[0]
        if stop is not None and stop.is_set() and proc.returncode != 0:
            result["error"] = "stopped"
        elif proc.returncode != 0:
            result["error"] = error_of(log_text, proc.returncode)
        else:
            found = {k: os.path.join(work, RESULT_NAMES[k]) for k in ("json", "seg", "preview", "blend")
                     if k in ("json", "seg") or k in wanted}
            for kind in (k for k in PLOTS if k in wanted):
                made = [f for f in os.listdir(plots) if f.endswith(f"_{kind}.png")]
                found[kind] = os.path.join(plots, made[0]) if made else None
            missing = [k for k, p in found.items() if not p or not os.path.isfile(p)]
            if missing:
                result["error"] = f"the worker wrote no {', '.join(missing)} (for {stem})"
            else:
                for key, p in found.items():
                    with open(p, "rb") as fh:
                        result["files"][key] = fh.read()
        if not result["error"]:
            result["log"] = ""  # nobody reads it: not worth sending back
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)


def error_of(log, code):
    """The worker's own error line, else its last words, else how it ended."""
    lines = [line.strip() for line in log.splitlines() if line.strip()]
    for line in reversed(lines):
        if line.startswith("pcaseg: error:"):
            return line[len("pcaseg: error:"):].strip()
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"Blender crashed ({name})" + (f"; its last words: {lines[-1]}" if lines else "")
    for line in reversed(lines):
        if "Error" in line or "error" in line:
            return line
    return f"the worker stopped with exit code {code}" + (f": {lines[-1]}" if lines else "")
