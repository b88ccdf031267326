#!/usr/bin/env bash
# PCASeg set-up for the tests and the example: idempotent, a few seconds when done.
#
#   apt (Debian): blender (3.4, used as `blender -b` and as a GUI under Xvfb),
#                 xvfb, xauth, Mesa, and the system python3 packages that
#                 Debian's Blender imports: numpy, scipy, pytest, hypothesis.
#                 mmdebstrap and bubblewrap (for the trixie chroot below).
#   .venv         Python 3.11 venv: numpy<2, scipy, pytest, hypothesis, bpy==5.0.1
#   .venv-bpy42   Python 3.11 venv: the same with bpy==4.2.23 (4.2 LTS)
#   .venv-bpy45   Python 3.11 venv: the same with bpy==4.5.17 (4.5 LTS)
#   .venv-bpy53   Python 3.13 venv: numpy>=2, scipy, pytest, hypothesis, bpy==5.3.1
#                 (the current release); Python 3.13 is found on PATH or in pyenv
#                 (the machine image has it there). Without one this venv is skipped
#                 with a line saying so, and so is its test stage.
#   trixie chroot Debian 13 (trixie) from Debian's archive with mmdebstrap, holding
#                 Debian's Blender 4.3 (a real Blender 4.x binary, Python 3.13,
#                 numpy 2) and its python3-scipy/pytest/hypothesis, xvfb; run
#                 through scripts/blender-trixie (bubblewrap). About 1.4 GB and
#                 3 minutes the first time; kept in /var/cache/pcaseg/trixie (outside
#                 the clone, so a new clone on the same machine reuses it).
#
# Each part is checked first and only (re)installed when something is missing,
# so a second run does nothing. Environment knobs:
#   PCASEG_SKIP_APT=1     do not touch apt (e.g. no root; the Debian-Blender
#                         stages then skip if blender is not there)
#   PCASEG_PYTHON=/path   the Python 3.11 used to create the venvs
#   PCASEG_PYTHON313=/path  the Python 3.13 for .venv-bpy53
#   PCASEG_SKIP_TRIXIE=1  no trixie chroot (its stages skip, saying so)
#   PCASEG_TRIXIE_ROOT=DIR  where the chroot goes (default /var/cache/pcaseg/trixie)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BPY_MAIN="5.0.1"
BPY_LTS="4.2.23"
BPY_LTS45="4.5.17"
BPY_CURRENT="5.3.1"
PIP_PKGS=("numpy>=1.24,<2" "scipy" "pytest" "hypothesis")
PIP_PKGS_NUMPY2=("numpy>=2" "scipy" "pytest" "hypothesis")
APT_PKGS=(blender xvfb xauth libgl1-mesa-dri
          python3-numpy python3-scipy python3-pytest python3-hypothesis
          mmdebstrap bubblewrap)
# What the trixie chroot holds (Debian 13's Blender 4.3 and what the tests need in it).
TRIXIE_PKGS=(blender xvfb xauth x11-apps libgl1-mesa-dri libegl1 libegl-mesa0 libgbm1 python3-numpy python3-scipy python3-pytest
             python3-hypothesis ca-certificates)
TRIXIE_ROOT="${PCASEG_TRIXIE_ROOT:-/var/cache/pcaseg/trixie}"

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
find_python() {  # MAJOR.MINOR [CANDIDATES...]: the first with venv and ensurepip
    local want="$1" c; shift
    for c in "$@"; do
        [ -n "$c" ] || continue
        if command -v "$c" >/dev/null 2>&1 &&
           "$c" -c "import sys, venv, ensurepip; sys.exit(sys.version_info[:2] != tuple(map(int, '$want'.split('.'))))" \
               >/dev/null 2>&1; then
            command -v "$c"
            return 0
        fi
    done
    return 1
}

pyenv_pythons() {  # MAJOR.MINOR: the interpreters of that version pyenv has (newest first)
    local root
    root="$(pyenv root 2>/dev/null || echo "${PYENV_ROOT:-$HOME/.pyenv}")"
    ls -d "$root/versions/$1".*/bin/python"$1" 2>/dev/null | sort -rV || true
}

# venv_ok DIR PYTHON_VERSION BPY_VERSION NUMPY_MAJOR: every package there, at the right
# version (no imports: fast)
venv_ok() {
    [ -x "$1/bin/python" ] || return 1
    "$1/bin/python" - "$2" "$3" "$4" <<'PY' >/dev/null 2>&1
import sys
from importlib.metadata import version
python_want, bpy_want, numpy_major = sys.argv[1], sys.argv[2], int(sys.argv[3])
assert "%d.%d" % sys.version_info[:2] == python_want
assert version("bpy") == bpy_want, version("bpy")
assert int(version("numpy").split(".")[0]) == numpy_major
for name in ("scipy", "pytest", "hypothesis"):
    version(name)
PY
}

make_venv() {  # DIR BPY_VERSION PYTHON_VERSION PYTHON (empty: no such Python) PIP_PACKAGES...
    local dir="$1" bpy="$2" pyver="$3" py="$4" numpy_major=1
    shift 4
    [[ " $* " == *"numpy>=2"* ]] && numpy_major=2
    if venv_ok "$dir" "$pyver" "$bpy" "$numpy_major"; then
        log "$(basename "$dir") ok (bpy $bpy, Python $pyver)"
        return 0
    fi
    if [ -x "$dir/bin/python" ] && ! "$dir/bin/python" -c "import sys; sys.exit('%d.%d' % sys.version_info[:2] != '$pyver')" 2>/dev/null; then
        log "$(basename "$dir"): not Python $pyver, made anew"
        rm -rf "$dir"
    fi
    if [ ! -x "$dir/bin/python" ]; then
        [ -n "$py" ] || return 3
        log "creating $(basename "$dir") with $py"
        "$py" -m venv "$dir"
    fi
    log "pip install into $(basename "$dir"): $* bpy==$bpy"
    "$dir/bin/python" -m pip install -q --disable-pip-version-check "$@" "bpy==$bpy"
    venv_ok "$dir" "$pyver" "$bpy" "$numpy_major" || { echo "setup: $dir still incomplete after pip install" >&2; exit 1; }
    log "$(basename "$dir") ready (bpy $bpy, Python $pyver)"
}

PY311="$(find_python 3.11 "${PCASEG_PYTHON:-}" python3.11 python3 /usr/bin/python3.11)" || PY311=""
for venv in ".venv:$BPY_MAIN" ".venv-bpy42:$BPY_LTS" ".venv-bpy45:$BPY_LTS45"; do
    make_venv "$ROOT/${venv%%:*}" "${venv#*:}" 3.11 "$PY311" "${PIP_PKGS[@]}" || {
        echo "setup: no Python 3.11 with venv found (bpy ${venv#*:} needs 3.11); set PCASEG_PYTHON" >&2
        exit 1
    }
done

# bpy 5.3 needs Python 3.13 exactly: this machine's, or pyenv's. Nothing downloads one
# (python.org is out of reach from CI), so without it the stage is skipped, and says so.
# shellcheck disable=SC2046
PY313="$(find_python 3.13 "${PCASEG_PYTHON313:-}" python3.13 $(pyenv_pythons 3.13))" || PY313=""
if ! make_venv "$ROOT/.venv-bpy53" "$BPY_CURRENT" 3.13 "$PY313" "${PIP_PKGS_NUMPY2[@]}"; then
    log "SKIPPED .venv-bpy53 (bpy $BPY_CURRENT): no Python 3.13 with venv on PATH or in pyenv" \
        "(pyenv root: $(pyenv root 2>/dev/null || echo 'no pyenv')); set PCASEG_PYTHON313;" \
        "the bpy53 stage and the 5.3 install test will be skipped"
fi

# ---------------------------------------------------------------- trixie chroot
# Debian 13's own Blender 4.3: the one real Blender 4.x binary a Debian 12 machine can
# have (Blender's own downloads are out of reach). A stamp lists what it was made with.
trixie_want="trixie ${TRIXIE_PKGS[*]}"
if [ "${PCASEG_SKIP_TRIXIE:-0}" = 1 ]; then
    log "SKIPPED the trixie chroot (PCASEG_SKIP_TRIXIE=1): its Blender 4.3 stages will be skipped"
elif [ "$(cat "$TRIXIE_ROOT/.pcaseg-stamp" 2>/dev/null)" = "$trixie_want" ]; then
    log "trixie chroot ok ($TRIXIE_ROOT: $("$ROOT/scripts/blender-trixie" --version 2>/dev/null | head -1))"
elif [ "$(id -u)" != 0 ] || ! command -v mmdebstrap >/dev/null || ! command -v bwrap >/dev/null; then
    log "SKIPPED the trixie chroot: needs root, mmdebstrap and bwrap (apt-get install mmdebstrap" \
        "bubblewrap); its Blender 4.3 stages will be skipped"
else
    log "making the trixie chroot in $TRIXIE_ROOT (mmdebstrap, Debian's archive; a few minutes)"
    rm -rf "$TRIXIE_ROOT.new"
    mkdir -p "$(dirname "$TRIXIE_ROOT")"
    if mmdebstrap --quiet --variant=apt --mode=root --include="$(IFS=,; echo "${TRIXIE_PKGS[*]}")" \
            trixie "$TRIXIE_ROOT.new" http://deb.debian.org/debian >"$TRIXIE_ROOT.log" 2>&1; then
        rm -rf "$TRIXIE_ROOT"
        mv "$TRIXIE_ROOT.new" "$TRIXIE_ROOT"
        echo "$trixie_want" > "$TRIXIE_ROOT/.pcaseg-stamp"
        log "trixie chroot ready: $("$ROOT/scripts/blender-trixie" --version 2>/dev/null | head -1)"
    else
        rm -rf "$TRIXIE_ROOT.new"
        log "SKIPPED the trixie chroot: mmdebstrap failed (log: $TRIXIE_ROOT.log);" \
            "its Blender 4.3 stages will be skipped"
    fi
fi
