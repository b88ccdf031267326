"""Decompose and Clear in the 3D Viewport's Object menu (Object Mode) and Face menu
(Edit Mode), with the hand-edit tools in the Face menu, so that the menus and F3 search
find them, not only the sidebar."""

import bpy

MENUS = ("VIEW3D_MT_object", "VIEW3D_MT_edit_mesh_faces")


def draw(self, context):
    layout = self.layout
    layout.separator()
    layout.operator("pcaseg.decompose", icon="MOD_EXPLODE")
    layout.operator("pcaseg.clear", text="Clear Decomposition")
    if context.mode == "EDIT_MESH":
        layout.operator("pcaseg.assign_to_part")
        layout.operator("pcaseg.assign_to_part", text="Assign to New Part").new_part = True
        layout.operator("pcaseg.merge_parts")
        layout.operator("pcaseg.split_part")
        layout.operator("pcaseg.move_cut")
        layout.operator("pcaseg.redecompose_part")


def register():
    for name in MENUS:
        getattr(bpy.types, name).append(draw)


def unregister():
    for name in MENUS:
        getattr(bpy.types, name).remove(draw)
