"""PCASeg's operators, one module each."""

from . import (assign_to_part, clear, create_armature, decompose, merge_parts, move_cut,
               redecompose_part, select_part, show_plot, split_part, split_parts)

modules = (decompose, clear, select_part, split_parts, create_armature, show_plot,
           merge_parts, assign_to_part, split_part, move_cut, redecompose_part)
