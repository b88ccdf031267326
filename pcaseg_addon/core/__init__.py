"""PCASeg's engine: the paper's pipeline on numpy arrays. Imports no bpy.

``core.mesh`` needs numpy only (the Blender layer shares its PolygonMesh); the pipeline
needs scipy, which Blender does not bundle, so it is imported on first use and its absence
is one ImportError that says what to install.
"""

from .mesh import MeshError

__all__ = ["decompose", "DecomposeResult", "MeshError", "Cancelled", "PRESETS"]
_PIPELINE = {"decompose", "DecomposeResult", "Cancelled", "PRESETS"}


def __getattr__(name):
    if name not in _PIPELINE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    try:
        import scipy  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "PCASeg needs scipy, which this Blender's Python does not have: install the "
            "extension package for your platform (it bundles scipy) or see docs/install.md."
        ) from exc
    from . import pipeline

    return getattr(pipeline, name)
