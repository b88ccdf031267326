"""A real Dask cluster on this machine for the --scheduler tests: a `dask scheduler` and
`dask worker`s as separate processes on 127.0.0.1, each in its own process group (so a
test can kill a whole "machine" with SIGKILL), always stopped at the end.

The scheduler and the workers run the Python that Debian's Blender runs (the system
python3, with Debian's python3-distributed: scripts/setup.sh installs it), so the
submitter, `blender -b -P pcaseg_addon/batch.py -- --scheduler tcp://...`, speaks to a
cluster of the same Dask version.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from bench.local_cluster import Cluster, batch_command  # noqa: E402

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
