#!/bin/sh
# Test-only worker command ($PCASEG_WORKER_COMMAND="crashing_blender.sh BLENDER ARGS..."):
# runs BLENDER ARGS..., except for a mesh file named crash.off, where Blender itself is made
# to segfault (and the run is noted in $PCASEG_TEST_CRASH_LOG).
for a in "$@"; do
    case "$a" in
        */crash.off)
            echo "$$" >> "$PCASEG_TEST_CRASH_LOG"
            exec "$1" -b --factory-startup --python-expr "import ctypes; ctypes.string_at(0)" ;;
    esac
done
exec "$@"
