"""Entry script of the batch command (blender/batch.py):

    blender -b [FILE.blend] -P pcaseg_addon/batch.py -- [options]
"""

if __name__ == "__main__":
    import importlib
    import os
    import sys

    import bpy

    package_dir = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, os.path.dirname(package_dir))
    package = importlib.import_module(os.path.basename(package_dir))
    if not hasattr(bpy.types.Object, "pcaseg"):  # not enabled as an add-on already
        package.register()
    code = importlib.import_module(package.__name__ + ".blender.batch").main()
    sys.stdout.flush()
    if code:
        sys.exit(code)
