"""Fixtures of the install tests (tests/install): built packages and scipy-free Blender Pythons.

The tests themselves run in plain Python (no bpy in the pytest process); each Blender
runs in a subprocess with a throw-away profile.

  packages           {'linux-x64': Path, 'legacy': Path, 'version': str}: built once per
                     session by tools.build_packages into build/install-test/dist (wheels
                     from build/wheel-cache, downloaded from PyPI the first time only), or
                     taken from $PCASEG_INSTALL_DIST (e.g. dist/ of a release build).
  scipyless_python   scipyless_python("5.0.1") -> Path of a Python with that bpy module and
                     numpy but no scipy: a venv in .venv-install/bpy-X.Y.Z/ whose
                     site-packages holds only links to bpy and numpy of the test venv that
                     has this bpy (.venv-bpy53, .venv, .venv-bpy45, .venv-bpy42; made by
                     scripts/setup.sh). Created on first use, reused after.
  isolated_env       isolated_env(tmp) -> (env, dirs): environment for a Blender subprocess
                     whose user resources, HOME and TMPDIR are all under tmp.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

VENV_INSTALL = ROOT / ".venv-install"
# bpy version -> the test venv that has it (scripts/setup.sh)
BPY_VENVS = {"5.3.1": ROOT / ".venv-bpy53", "5.0.1": ROOT / ".venv", "4.5.17": ROOT / ".venv-bpy45",
             "4.2.23": ROOT / ".venv-bpy42"}
LINK = ("bpy", "numpy", "numpy.libs")  # all a bpy session needs; bpy's requests/zstandard are lazy
FORBIDDEN = ("scipy",)


@pytest.fixture(scope="session")
def packages(tmp_path_factory):
    from tools import build_packages as bp

    version = bp.project_version()
    names = bp.package_names(version, ("linux-x64",))
    given = os.environ.get("PCASEG_INSTALL_DIST")
    if given:
        out = Path(given).resolve()
    else:
        out = ROOT / "build" / "install-test" / "dist"
        try:
            bp.build(platforms=("linux-x64",), out_dir=str(out), staging=str(ROOT / "build" / "install-test" /
                                                                                "staging"))
        except bp.BuildError as exc:
            pytest.fail("tools.build_packages failed: %s" % exc)
    found = {key: out / name for key, name in names.items()}
    missing = [str(p) for p in found.values() if not p.is_file()]
    if missing:
        pytest.fail("packages missing: %s" % ", ".join(missing))
    found["version"] = version
    return found


def _site_packages(venv):
    hits = sorted((venv / "lib").glob("python3*/site-packages"))
    return hits[0] if hits else None


def _make_scipyless_venv(bpy_version):
    src = BPY_VENVS[bpy_version]
    src_site = _site_packages(src) if src.exists() else None
    if src_site is None or not (src_site / "bpy").is_dir():
        pytest.skip("needs %s with bpy %s (scripts/setup.sh makes it)" % (src.name, bpy_version))
    dest = VENV_INSTALL / ("bpy-" + bpy_version)
    python = dest / "bin" / "python"
    site = _site_packages(dest) if dest.exists() else None
    if site is not None and all((site / n).resolve() == (src_site / n).resolve() for n in LINK
                                if (src_site / n).exists()) and python.exists():
        return python
    tmp = VENV_INSTALL / (".tmp-bpy-%s-%d" % (bpy_version, os.getpid()))
    subprocess.run([str(src / "bin" / "python"), "-m", "venv", "--without-pip", "--clear", str(tmp)],
                   check=True, capture_output=True)
    tmp_site = _site_packages(tmp)
    for name in LINK:
        if (src_site / name).exists():
            (tmp_site / name).symlink_to((src_site / name).resolve(), target_is_directory=True)
    # the venv's own paths are baked into bin/ scripts only (we use bin/python, a link): renaming is safe
    if dest.exists():
        import shutil

        shutil.rmtree(dest)
    os.replace(tmp, dest)
    return python


@pytest.fixture(scope="session")
def scipyless_python():
    made = {}

    def get(bpy_version):
        if bpy_version not in made:
            python = _make_scipyless_venv(bpy_version)
            probe = subprocess.run(
                [str(python), "-c", "import importlib.util as u, numpy; "
                 "print(u.find_spec('scipy') is None, u.find_spec('bpy') is not None)"],
                capture_output=True, text=True, env=clean_env())
            assert probe.stdout.split() == ["True", "True"], (
                "%s should have bpy and no scipy: %s %s" % (python, probe.stdout, probe.stderr))
            made[bpy_version] = python
        return made[bpy_version]

    return get


def clean_env(**extra):
    """The environment minus anything that points Python or Blender elsewhere (a child
    Blender's environment, pcaseg_addon/child_env.py, without the tests' own settings)."""
    from pcaseg_addon.child_env import clean_environment

    return clean_environment(drop_prefixes=("BLENDER_", "VIRTUAL_ENV", "PCASEG_"),
                             PYTHONDONTWRITEBYTECODE="1", **extra)


@pytest.fixture
def isolated_env():
    def make(tmp):
        dirs = {name: Path(tmp) / name for name in ("user", "home", "tmp")}
        for d in dirs.values():
            d.mkdir(parents=True, exist_ok=True)
        env = clean_env(BLENDER_USER_RESOURCES=str(dirs["user"]),
                        BLENDER_USER_CONFIG=str(dirs["user"] / "config"),
                        BLENDER_USER_SCRIPTS=str(dirs["user"] / "scripts"),
                        BLENDER_USER_DATAFILES=str(dirs["user"] / "datafiles"),
                        HOME=str(dirs["home"]), TMPDIR=str(dirs["tmp"]),
                        XDG_CONFIG_HOME=str(dirs["home"] / ".config"),
                        XDG_CACHE_HOME=str(dirs["home"] / ".cache"))
        return env, dirs

    return make


TRIXIE_BLENDER = ROOT / "scripts" / "blender-trixie"


@pytest.fixture(scope="session")
def blender4_binary():
    """scripts/blender-trixie: Debian trixie's Blender 4.3 (the chroot scripts/setup.sh makes),
    a real Blender 4.x binary; skips, saying why, when the chroot is not there."""
    try:
        out = subprocess.run([str(TRIXIE_BLENDER), "--version"], capture_output=True, text=True,
                             timeout=120, env=clean_env())
    except (OSError, subprocess.TimeoutExpired) as exc:
        pytest.skip("no Blender 4.x binary: %s (%s)" % (TRIXIE_BLENDER, exc))
    first = (out.stdout.strip().splitlines() or [""])[0]
    if out.returncode != 0 or not first.startswith("Blender 4."):
        pytest.skip("no Blender 4.x binary: %s says %r %s (scripts/setup.sh makes its trixie chroot; "
                    "PCASEG_SKIP_TRIXIE=1 leaves it out)" % (TRIXIE_BLENDER, first, out.stderr.strip()[-300:]))
    return str(TRIXIE_BLENDER)
