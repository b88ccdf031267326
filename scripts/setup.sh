#!/usr/bin/env bash
# PCASeg set-up for the tests and the example: idempotent, a few seconds when done.
#
#   apt (Debian): blender (3.4, used as `blender -b` and as a GUI under Xvfb),
#                 xvfb, xauth, Mesa, and the system python3 packages that
#                 Debian's Blender imports: numpy, scipy, pytest, hypothesis, and
#                 Dask's distributed (for --scheduler and tests/cluster).
#   .venv         Python 3.11 venv: numpy<2, scipy, pytest, hypothesis, bpy==5.0.1
#   .venv-bpy42   Python 3.11 venv: the same with bpy==4.2.23 (latest 4.2 LTS)
#
# Each part is checked first and only (re)installed when something is missing,
# so a second run does nothing. Environment knobs:
#   PCASEG_SKIP_APT=1     do not touch apt (e.g. no root; the Debian-Blender
#                         stages then skip if blender is not there)
#   PCASEG_PYTHON=/path   the Python 3.11 used to create the venvs
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BPY_MAIN="5.0.1"
BPY_LTS="4.2.23"
PIP_PKGS=("numpy>=1.24,<2" "scipy" "pytest" "hypothesis")
APT_PKGS=(blender xvfb xauth libgl1-mesa-dri
          python3-numpy python3-scipy python3-pytest python3-hypothesis python3-distributed)

log() { echo "setup: $*"; }

# One set-up at a time (the example and the tests may start together).
LOCK="/tmp/pcaseg-setup-$(printf '%s' "$ROOT" | md5sum | cut -c1-12).lock"
exec 9>"$LOCK"
flock 9

# ---------------------------------------------------------------- apt
if [ "${PCASEG_SKIP_APT:-0}" != 1 ]; then
    missing=()
    for p in "${APT_PKGS[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' \
            || missing+=("$p")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        SUDO=""
        if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
        log "apt-get install ${missing[*]}"
        export DEBIAN_FRONTEND=noninteractive
        $SUDO apt-get -o DPkg::Lock::Timeout=900 update -qq
        $SUDO apt-get -o DPkg::Lock::Timeout=900 install -y -qq --no-install-recommends \
            "${missing[@]}" >/dev/null
    fi
    log "apt packages present: ${APT_PKGS[*]}"
fi

# ---------------------------------------------------------------- venvs
find_python() {
    local c
    for c in ${PCASEG_PYTHON:-} python3.11 python3 /usr/bin/python3.11; do
        if command -v "$c" >/dev/null 2>&1 &&
           "$c" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info[:2] != (3, 11))' \
               >/dev/null 2>&1; then
            command -v "$c"
            return 0
        fi
    done
    return 1
}

# venv_ok DIR BPY_VERSION: every package there, at the right version (no imports: fast)
venv_ok() {
    [ -x "$1/bin/python" ] || return 1
    "$1/bin/python" - "$2" <<'PY' >/dev/null 2>&1
import sys
from importlib.metadata import version
bpy_want = sys.argv[1]
assert sys.version_info[:2] == (3, 11)
assert version("bpy") == bpy_want, version("bpy")
assert int(version("numpy").split(".")[0]) < 2
for name in ("scipy", "pytest", "hypothesis"):
    version(name)
PY
}

make_venv() {  # DIR BPY_VERSION
    local dir="$1" bpy="$2" py
    if venv_ok "$dir" "$bpy"; then
        log "$(basename "$dir") ok (bpy $bpy)"
        return 0
    fi
    if [ ! -x "$dir/bin/python" ]; then
        py="$(find_python)" || { echo "setup: no Python 3.11 with venv found (bpy $bpy needs 3.11); set PCASEG_PYTHON" >&2; exit 1; }
        log "creating $(basename "$dir") with $py"
        "$py" -m venv "$dir"
    fi
    log "pip install into $(basename "$dir"): ${PIP_PKGS[*]} bpy==$bpy"
    "$dir/bin/python" -m pip install -q --disable-pip-version-check "${PIP_PKGS[@]}" "bpy==$bpy"
    venv_ok "$dir" "$bpy" || { echo "setup: $dir still incomplete after pip install" >&2; exit 1; }
    log "$(basename "$dir") ready (bpy $bpy)"
}

make_venv "$ROOT/.venv" "$BPY_MAIN"
make_venv "$ROOT/.venv-bpy42" "$BPY_LTS"
