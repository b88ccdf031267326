"""The folder batch on a real Dask cluster (--scheduler tcp://127.0.0.1:PORT): a scheduler
and two workers as separate processes here, the submitter a real `blender -b`.

Each test checks the guarantees of the local batch (labels, summary.csv, resume, no
partial file in OUT) under one kind of trouble: a worker machine dying (SIGKILL of its
whole process group), the submitter interrupted (SIGINT, as Ctrl C), a mesh that crashes
Blender and one that kills every worker that runs it.
"""

import collections
import csv
import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

from conftest import RUN_TIMEOUT
from bench.local_cluster import Process, batch_command, wait_for

from pcaseg_addon.blender import batch_task

HERE = Path(__file__).resolve().parent


def rows_of(out):
    with open(out / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def progress_names(log_text):
    """The mesh of each progress line ([k/N] name: ...)."""
    return re.findall(r"^\[\d+/\d+\] (\S+): ", log_text, re.M)


def assert_same_labels(out, reference, names):
    for name in names:
        assert (out / f"{name}.seg").read_bytes() == (reference / f"{name}.seg").read_bytes(), name


def done_names(out):
    return sorted(f[:-5] for f in os.listdir(out) if f.endswith(".json"))


def only_results_in(out, names):
    expected = {f"{n}.{ext}" for n in names for ext in ("json", "seg")} | {"summary.csv"}
    assert sorted(os.listdir(out)) == sorted(expected)  # no .part, no .pcaseg-work


def copy_meshes(meshes, folder, names):
    folder.mkdir()
    for name, source in names.items():
        shutil.copy2(meshes / f"{source}.off", folder / f"{name}.off")  # mtime kept
    return folder


def test_forty_meshes_on_two_workers_one_killed(cluster, blender, meshes, reference, tmp_path):
    c = cluster()
    doomed, _ = c.add_worker("doomed"), c.add_worker("survivor")
    c.wait_for_workers()
    out = tmp_path / "out"
    submitter = Process(batch_command(blender, "--input", meshes, "--out-dir", out,
                                      "--scheduler", c.address), tmp_path / "submitter.log")
    try:
        # SIGKILL the whole worker (nanny, worker, its Blender) while it runs a mesh.
        wait_for("5 meshes done and a Blender running on the doomed worker",
                 lambda: out.is_dir() and len(done_names(out)) >= 5
                 and any(name.startswith("blender") for _, name in doomed.group()),
                 RUN_TIMEOUT)
        doomed.kill_group(signal.SIGKILL)
        assert submitter.proc.wait(RUN_TIMEOUT) == 0, submitter.text()[-3000:]
    finally:
        submitter.stop()
    log = submitter.text()
    names = sorted(p.stem for p in meshes.iterdir())
    assert "0 already done, 40 to do on Dask at tcp://127.0.0.1:" in log and "2 workers" in log
    rows = rows_of(out)
    assert sorted(collections.Counter(r["mesh"] for r in rows).items()) == \
        [(f"{n}.off", 1) for n in names]
    assert all(r["error"] == "" for r in rows), rows
    assert sorted(progress_names(log)) == names  # each mesh finished once
    only_results_in(out, names)
    assert_same_labels(out, reference, names)
    same = [k for k in rows[0] if k != "seconds"]
    assert [[r[k] for k in same] for r in rows] == [[r[k] for k in same] for r in rows_of(reference)]


def test_interrupted_submitter_resumes(cluster, blender, meshes, reference, tmp_path):
    c = cluster()
    workers = [c.add_worker("w1"), c.add_worker("w2")]
    c.wait_for_workers()
    folder = copy_meshes(meshes, tmp_path / "twelve", {f"creature{i:02d}": f"creature{i:02d}"
                                                       for i in range(12)})
    names = sorted(p.stem for p in folder.iterdir())
    out = tmp_path / "out"
    argv = batch_command(blender, "--input", folder, "--out-dir", out, "--scheduler", c.address)
    first = Process(argv, tmp_path / "first.log")
    try:
        wait_for("3 meshes done", lambda: out.is_dir() and len(done_names(out)) >= 3, RUN_TIMEOUT)
        os.kill(first.pid, signal.SIGINT)  # Ctrl C on the submitter alone
        assert first.proc.wait(120) == 130, first.text()[-3000:]
    finally:
        first.stop()
    assert "stopped; run the same command again to resume" in first.text()
    # The outstanding tasks are cancelled and the Blender processes under way stopped.
    wait_for("no Blender left on the workers",
             lambda: not any(n.startswith("blender") for w in workers for _, n in w.group()), 60)
    finished = {n: ((out / f"{n}.json").stat().st_mtime_ns, (out / f"{n}.seg").read_bytes())
                for n in done_names(out)}
    assert 3 <= len(finished) < 12
    assert not [f for f in os.listdir(out) if f.endswith(".part")]

    second = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT)
    assert second.returncode == 0, second.stderr[-3000:]
    assert f"{len(finished)} already done, {12 - len(finished)} to do" in second.stderr
    assert sorted(progress_names(second.stderr)) == sorted(set(names) - set(finished))
    for n, (mtime, seg) in finished.items():  # not redone
        assert (out / f"{n}.json").stat().st_mtime_ns == mtime and (out / f"{n}.seg").read_bytes() == seg
    assert sorted(r["mesh"] for r in rows_of(out)) == [f"{n}.off" for n in names]
    only_results_in(out, names)
    assert_same_labels(out, reference, names)


def test_poisoned_meshes_fail_and_the_rest_finish(cluster, blender, meshes, reference, tmp_path):
    """crash.off makes Blender segfault: a failed mesh at once (it would crash again), the
    worker lives on. poison.off kills the worker process that runs it: Dask gives it to
    another worker, and after allowed-failures (3) + 1 dead workers marks it failed."""
    crash_log, poison_log = tmp_path / "crashes.txt", tmp_path / "poisonings.txt"
    command = [str(HERE / "crashing_blender.sh")] + \
        batch_command(blender)[:-1] + ["--"]
    env = {batch_task.WORKER_COMMAND_ENV: " ".join(command), "PCASEG_TEST_CRASH_LOG": str(crash_log),
           "PCASEG_TEST_POISON": "poison", "PCASEG_TEST_POISON_LOG": str(poison_log)}
    c = cluster()
    for name in ("w1", "w2"):
        c.add_worker(name, env=env, preload=HERE / "poison_worker.py")
    c.wait_for_workers()
    good = {f"creature{i:02d}": f"creature{i:02d}" for i in range(4)}
    folder = copy_meshes(meshes, tmp_path / "six", dict(good, crash="creature04", poison="creature05"))
    out = tmp_path / "out"
    run = subprocess.run(batch_command(blender, "--input", folder, "--out-dir", out,
                                       "--scheduler", c.address),
                         capture_output=True, text=True, timeout=RUN_TIMEOUT)
    assert run.returncode == 1, run.stderr[-3000:]
    errors = {r["mesh"]: r["error"] for r in rows_of(out)}
    assert errors["crash.off"].startswith("Blender crashed (SIGSEGV)"), errors
    assert "killed every worker that ran it, 4 of them" in errors["poison.off"], errors
    assert [errors[f"{n}.off"] for n in good] == [""] * 4, errors
    deaths = len(poison_log.read_text().splitlines())
    assert deaths == 4  # allowed-failures 3, then failed
    # A returned failure is not retried (a raise would be, RETRIES times); the crash runs
    # again only when its result was lost with a worker that the poison killed first.
    assert 1 <= len(crash_log.read_text().split()) <= 1 + deaths
    assert_same_labels(out, reference, good)
    # Blender's output for the crash is kept; the poisoned mesh never got to say anything.
    assert os.listdir(out / ".pcaseg-work") == ["crash"]
    assert (out / ".pcaseg-work" / "crash" / "log.txt").read_text().strip()


@pytest.mark.parametrize("code, words", [(-11, "Blender crashed (SIGSEGV)"),
                                         (1, "the worker stopped with exit code 1")])
def test_error_of(code, words):
    assert batch_task.error_of("Blender 3.4\nsome output\n", code).startswith(words)
    assert batch_task.error_of("x\npcaseg: error: bad mesh\nBlender quit\n", code) == "bad mesh"


def test_worker_command_on_a_machine_without_the_submitters_blender(monkeypatch, tmp_path):
    monkeypatch.delenv(batch_task.WORKER_COMMAND_ENV, raising=False)
    missing = [str(tmp_path / "no-blender"), "-b", "-P", str(tmp_path / "batch.py"), "--"]
    with pytest.raises(FileNotFoundError, match=batch_task.WORKER_COMMAND_ENV):
        batch_task.worker_command(missing)
    monkeypatch.setenv(batch_task.WORKER_COMMAND_ENV, "'/opt/my blender/blender' -b -c pcaseg")
    assert batch_task.worker_command(missing) == ["/opt/my blender/blender", "-b", "-c", "pcaseg"]
