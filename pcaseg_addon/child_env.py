"""The environment of a Blender (or bpy-module Python) that PCASeg starts: the folder
batch's workers, and the tests' child Blenders.

A parent Blender's settings must not leak into a child that may be another Blender:
the bpy module 5.3 sets OCIO to its own colour configuration (OpenColorIO 2.5) for
the whole process, and a Blender built with an older OpenColorIO (Debian's 3.4 has
2.1) started with it fails to load it; PYTHONPATH or PYTHONHOME meant for one
Blender's Python point another Blender at the wrong standard library.
"""

import os

# Set by a Blender or the bpy module for itself; never meant for another Blender.
BLENDER_SET = ("OCIO", "MATERIALX_SEARCH_PATH", "PXR_MTLX_STDLIB_SEARCH_PATHS",
               "SYCL_UR_USE_LEVEL_ZERO_V2")


def clean_environment(keep_python=False, drop_prefixes=(), **extra):
    """A copy of the environment the process started with, without what points a
    child Blender at the parent's colour configuration or Python.

    `keep_python` keeps PYTHON* (for a child that is this same Python, which may
    find bpy through PYTHONPATH); `drop_prefixes` removes more names; `extra` sets some.
    os.environ is the environment at start-up: what Blender set later with setenv
    (the bpy module's OCIO) is not in it, and BLENDER_SET is removed in any case.
    """
    drop = tuple(drop_prefixes) + (() if keep_python else ("PYTHON",))
    env = {k: v for k, v in os.environ.items()
           if k not in BLENDER_SET and not (drop and k.startswith(drop))}
    env.update(extra)
    return env
