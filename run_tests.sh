#!/usr/bin/env bash
# PCASeg's test command: every test, in every Blender.
#
#   ./run_tests.sh                    set up (scripts/setup.sh), then all stages
#   ./run_tests.sh core gui           only some stages
#   ./run_tests.sh -- -k smoke -x     extra pytest arguments for every stage
#
# Stages, in order:
#   core     tests/core with plain pytest (.venv: Python 3.11, numpy<2, scipy)
#   bpy53    tests/blender under the bpy module 5.3.1 (the current release; Python 3.13,
#            numpy 2: .venv-bpy53)
#   bpy50    tests/blender under the bpy module 5.0.1 from PyPI (.venv)
#   bpy45    tests/blender under the bpy module 4.5.17 LTS from PyPI (.venv-bpy45)
#   bpy42    tests/blender under the bpy module 4.2.23 LTS from PyPI (.venv-bpy42)
#   blender  tests/blender inside Debian's Blender 3.4: blender -b --factory-startup
#            --python-exit-code 1 --python tests/run_in_blender.py -- tests/blender
#   blender4 the same inside a real Blender 4.x binary: Debian trixie's 4.3 (Python 3.13,
#            numpy 2) from the chroot scripts/setup.sh makes, via scripts/blender-trixie
#   gui      tests/gui: Debian's Blender with a real window under Xvfb
#   install  tests/install: build the linux-x64 and legacy packages (tools/build_packages),
#            install/enable/decompose/remove them in bpy 5.3.1, 5.0.1, 4.5.17, 4.2.23 and
#            Debian's Blender; in trixie's Blender 4.3: `blender -c pcaseg`, and Install
#            from Disk in its GUI under Xvfb with the sidebar screenshot
# A stage whose Blender is missing is not run, and the summary says so with the reason.
# then a summary: passed / failed / skipped per stage and a TOTAL line.
# Exit status: 0 when nothing failed, 1 otherwise.
#
# Environment: PCASEG_SKIP_SETUP=1 skips scripts/setup.sh; PCASEG_STAGE_TIMEOUT
# (seconds, default 900) bounds each stage; PCASEG_JOBS (default 2) stages run at a
# time; results go to build/test-results/ (JUnit XML, logs, the GUI screenshots).
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT"

ALL_STAGES=(core bpy53 bpy50 bpy45 bpy42 blender blender4 gui install)
stages=()
extra=()
while [ $# -gt 0 ]; do
    case "$1" in
        --) shift; extra=("$@"); break ;;
        -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
        core|bpy53|bpy50|bpy45|bpy42|blender|blender4|gui|install) stages+=("$1"); shift ;;
        *) echo "run_tests.sh: unknown stage '$1' (stages: ${ALL_STAGES[*]}; pytest options go after --)" >&2; exit 2 ;;
    esac
done
[ ${#stages[@]} -gt 0 ] || stages=("${ALL_STAGES[@]}")

T0=$(date +%s)
if [ "${PCASEG_SKIP_SETUP:-0}" != 1 ]; then
    scripts/setup.sh || { echo "run_tests.sh: set-up failed" >&2; exit 1; }
fi

OUT="$ROOT/build/test-results"
rm -rf "$OUT"
mkdir -p "$OUT"
export PYTHONDONTWRITEBYTECODE=1
unset PYTHONPATH PYTHONHOME
STAGE_TIMEOUT="${PCASEG_STAGE_TIMEOUT:-900}"
PYTEST_OPTS=(-ra --durations=5)

# Stages run PCASEG_JOBS at a time (default 2: the machine's cores; most of a Blender
# stage is one Python thread), the longest first; each one's output is printed when it
# ends, and the summary lists them in the order above.
JOBS="${PCASEG_JOBS:-2}"
RUN_FIRST=(install blender4 bpy53 bpy45 bpy42 bpy50 blender core gui)
stage_order() { local i; for i in "${!ALL_STAGES[@]}"; do [ "${ALL_STAGES[$i]}" = "$1" ] && echo $((i + 1)); done; }

run_stage() {  # NAME LABEL EXPECT_BLENDER COMMAND...
    local name="$1" label="$2" expect="$3"; shift 3
    local order
    order="$(stage_order "$name")"
    while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
    echo "######## [$name] $label: started $(date -u +%H:%M:%S)"
    (
        t=$(date +%s%N)
        PCASEG_EXPECT_BLENDER="$expect" timeout --kill-after=30 "$STAGE_TIMEOUT" "$@" \
            --basetemp="$OUT/tmp-$name" >"$OUT/$name.log" 2>&1 </dev/null
        rc=$?
        [ $rc -eq 124 ] && echo "run_tests.sh: stage $name timed out after $STAGE_TIMEOUT s" >>"$OUT/$name.log"
        tenths=$(( ($(date +%s%N) - t) / 100000000 ))
        printf 'name=%s\nlabel=%s\norder=%d\nrc=%d\nseconds=%d.%d\n' "$name" "$label" "$order" "$rc" \
            $((tenths / 10)) $((tenths % 10)) > "$OUT/$name.stage"
        {
            flock 8
            echo
            echo "######## [$name] $label: $((tenths / 10)) s, exit $rc"
            echo "######## $*"
            cat "$OUT/$name.log"
        } 8>"$OUT/.print.lock"
    ) &
}

skip_stage() {  # NAME LABEL REASON
    echo "######## [$1] $2: not run: $3"
    printf 'name=%s\nlabel=%s\norder=%d\nrc=0\nseconds=0\nskipped=%s\n' "$1" "$2" "$(stage_order "$1")" "$3" \
        > "$OUT/$1.stage"
}

bpy_version() { "$1/bin/python" -c 'import importlib.metadata as m; print(m.version("bpy"))' 2>/dev/null || echo "?"; }
BLENDER_BIN="$(command -v blender || true)"
DEBIAN_BLENDER="?"
[ -n "$BLENDER_BIN" ] && DEBIAN_BLENDER="$("$BLENDER_BIN" --version 2>/dev/null | sed -n 's/^Blender \([0-9.]*\).*/\1/p' | head -1)"

queue=()
for stage in "${RUN_FIRST[@]}"; do
    [[ " ${stages[*]} " == *" $stage "* ]] && queue+=("$stage")
done
for stage in "${queue[@]}"; do
    case "$stage" in
    core)
        run_stage core "core (plain Python $(.venv/bin/python -c 'import sys; print(sys.version.split()[0])'), no Blender)" "" \
            .venv/bin/python -m pytest tests/core "${PYTEST_OPTS[@]}" --junitxml="$OUT/core.xml" "${extra[@]}" ;;
    bpy50)
        v="$(bpy_version .venv)"
        run_stage bpy50 "Blender $v (bpy module, PyPI)" "$v" \
            .venv/bin/python -m pytest tests/blender "${PYTEST_OPTS[@]}" --junitxml="$OUT/bpy50.xml" "${extra[@]}" ;;
    bpy53|bpy45|bpy42)
        venv=".venv-$stage"
        lts=""; [ "$stage" != bpy53 ] && lts=" LTS"
        if [ ! -x "$venv/bin/python" ]; then
            skip_stage "$stage" "Blender bpy module ($venv)" "no $venv (scripts/setup.sh says why: for bpy53, no Python 3.13)"
        else
            v="$(bpy_version "$venv")"
            run_stage "$stage" "Blender $v$lts (bpy module, PyPI, Python $("$venv/bin/python" -c 'import sys; print(sys.version.split()[0])'))" "$v" \
                "$venv/bin/python" -m pytest tests/blender "${PYTEST_OPTS[@]}" --junitxml="$OUT/$stage.xml" "${extra[@]}"
        fi ;;
    blender)
        if [ -z "$BLENDER_BIN" ]; then
            skip_stage blender "Debian Blender (blender -b)" "no blender on PATH (apt-get install blender)"
        else
            run_stage blender "Blender $DEBIAN_BLENDER (Debian binary, blender -b)" "$DEBIAN_BLENDER" \
                "$BLENDER_BIN" -b --factory-startup --python-exit-code 1 --python tests/run_in_blender.py -- \
                tests/blender "${PYTEST_OPTS[@]}" --junitxml="$OUT/blender.xml" "${extra[@]}"
        fi ;;
    blender4)
        b4="$ROOT/scripts/blender-trixie"
        v4="$("$b4" --version 2>/dev/null | sed -n 's/^Blender \([0-9.]*\).*/\1/p' | head -1)"
        if [ -z "$v4" ]; then
            skip_stage blender4 "Blender 4.x binary (Debian trixie chroot)" "no trixie chroot (scripts/setup.sh makes it; needs root, mmdebstrap, bwrap)"
        else
            PCASEG_BLENDER=/usr/bin/blender run_stage blender4 "Blender $v4 (Debian trixie binary, blender -b)" "$v4" \
                "$b4" -b --factory-startup --python-exit-code 1 --python tests/run_in_blender.py -- \
                tests/blender "${PYTEST_OPTS[@]}" --junitxml="$OUT/blender4.xml" "${extra[@]}"
        fi ;;
    gui)
        if [ -z "$BLENDER_BIN" ]; then
            skip_stage gui "Debian Blender GUI (Xvfb)" "no blender on PATH (apt-get install blender xvfb)"
        else
            PCASEG_GUI_OUT="$OUT/gui" run_stage gui "Blender $DEBIAN_BLENDER GUI (Debian binary, Xvfb)" "" \
                .venv/bin/python -m pytest tests/gui "${PYTEST_OPTS[@]}" --junitxml="$OUT/gui.xml" "${extra[@]}"
        fi ;;
    install)
        PCASEG_GUI_OUT="$OUT/gui4" run_stage install "install: packages into Blender $(bpy_version .venv-bpy53), $(bpy_version .venv), $(bpy_version .venv-bpy45), $(bpy_version .venv-bpy42), $DEBIAN_BLENDER, trixie's 4.x" "" \
            .venv/bin/python -m pytest tests/install "${PYTEST_OPTS[@]}" --junitxml="$OUT/install.xml" "${extra[@]}" ;;
    esac
done

wait
echo
python3 scripts/test_summary.py "$OUT"
status=$?
echo "run_tests.sh: $(( $(date +%s) - T0 )) s in all; results in $OUT"
exit $status
