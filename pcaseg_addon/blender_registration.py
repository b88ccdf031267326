"""Registers PCASeg's Blender classes; kept apart so that `import pcaseg_addon` needs no bpy."""

import bpy

from . import operators, panels, properties
from .blender import display, edits

_modules = (properties, *operators.modules, *panels.modules, display, edits)
_cli_handle = None


def register():
    global _cli_handle
    for module in _modules:
        module.register()
    # `blender -c pcaseg ...` on Blender 4.2+ (the same options as batch.py).
    if hasattr(bpy.utils, "register_cli_command"):
        from .blender import batch

        _cli_handle = bpy.utils.register_cli_command("pcaseg", batch.cli_command)


def unregister():
    global _cli_handle
    if _cli_handle is not None:
        bpy.utils.unregister_cli_command(_cli_handle)
        _cli_handle = None
    for module in reversed(_modules):
        module.unregister()


def is_registered():
    return hasattr(bpy.types.Object, "pcaseg")
