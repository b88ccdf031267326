"""PCASeg's sidebar panels (3D Viewport > Sidebar > PCASeg) and menu entries."""

from . import main, menus

modules = (main, menus)
