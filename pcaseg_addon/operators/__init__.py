"""PCASeg's operators, one module each."""

from . import clear, create_armature, decompose, select_part, show_plot, split_parts

modules = (decompose, clear, select_part, split_parts, create_armature, show_plot)
